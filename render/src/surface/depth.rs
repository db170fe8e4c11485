//! [`DepthBuffer`]: the opaque surface's depth and shaded colour per pixel of one frame.

use rayon::prelude::*;
use tetvis_mesh::vector::{dot, norm, sub};

use super::OpaqueSurface;
use crate::camera::Camera;
use crate::image::{Image, MAX_PIXELS};
use crate::raycast::{det, frame_bound, side_exact};
use crate::RenderError;

/// Rows per band of the parallel loop (a band's rays are made once).
const BAND: u32 = 16;

/// No triangle.
const NONE: u32 = u32::MAX;

/// The opaque surface as one frame sees it: per pixel, the depth of the nearest triangle
/// along the pixel's ray and its shaded colour (the rule is [`OpaqueSurface`]'s).
///
/// Which triangle a ray meets is decided exactly, by the ray caster's edge tests (the signs
/// of `orient3d(p, q, a, b)` over the triangle's edges, ties broken by a symbolic
/// perturbation), so a ray through an edge or vertex that triangles share meets exactly
/// one of them; the depth is the hit point's distance along the unit ray direction. Equal
/// depths go to the triangle of lowest index: the buffer is the same at any thread count.
///
/// ```
/// use tetvis_render::{Camera, DepthBuffer, OpaqueSurface, Projection};
///
/// // A square at z = 1, seen face-on from z = 5 along −z.
/// let (a, b, c, d) = ([-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [-1.0, 1.0, 1.0]);
/// let square = OpaqueSurface::from_triangles(&[[a, b, c], [a, c, d]], [0.5, 0.25, 1.0])?;
/// let camera = Camera::new(
///     [0.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0],
///     Projection::Orthographic { height: 4.0 }, 8, 8,
/// )?;
/// let depth = DepthBuffer::new(&square, &camera)?;
/// assert_eq!(depth.t(4, 4), 4.0);
/// assert_eq!(depth.color(4, 4), Some([0.5, 0.25, 1.0])); // face-on: 0.2 + 0.8·1
/// assert_eq!(depth.t(0, 0), f64::INFINITY); // outside the square
/// assert_eq!(depth.hits(), 16);
/// # Ok::<(), tetvis_render::RenderError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct DepthBuffer {
    width: u32,
    height: u32,
    t: Vec<f64>,
    depth: Vec<f64>,
    color: Vec<[f64; 3]>,
    hits: u64,
    tests: u64,
}

impl DepthBuffer {
    /// The depth buffer of `surface` for `camera`'s image (triangles binned by their
    /// projected boxes into bands of rows, the bands tested in parallel).
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for an image of more than
    /// [`MAX_PIXELS`](crate::image::MAX_PIXELS) pixels; [`RenderError::BadCamera`] when the
    /// camera is so far from the surface that the exact ray tests' coordinates overflow.
    pub fn new(surface: &OpaqueSurface, camera: &Camera) -> Result<Self, RenderError> {
        let (w, h) = (camera.width(), camera.height());
        let n = u64::from(w) * u64::from(h);
        let n = usize::try_from(n)
            .ok()
            .filter(|_| n <= MAX_PIXELS)
            .ok_or_else(|| {
                RenderError::BadOptions(format!(
                    "image size {w}×{h} is more than {MAX_PIXELS} pixels"
                ))
            })?;
        let (bound, _) = frame_bound(camera, &surface.surface.bounds());
        if !bound.is_finite() {
            return Err(RenderError::BadCamera(
                "the camera is too far from the surface for the exact ray tests (coordinates \
                 overflow)"
                    .into(),
            ));
        }
        let boxes: Vec<Option<[u32; 4]>> = (0..surface.num_triangles())
            .into_par_iter()
            .map(|t| pixel_box(camera, surface.surface.triangle_points(t)))
            .collect();
        let bands = h.div_ceil(BAND);
        let (offsets, list) = bin(&boxes, bands);
        let mut out = Self {
            width: w,
            height: h,
            t: vec![f64::INFINITY; n],
            depth: vec![f64::INFINITY; n],
            color: vec![[0.0; 3]; n],
            hits: 0,
            tests: 0,
        };
        let rows = (BAND * w) as usize;
        let counts: Vec<(u64, u64)> = out
            .t
            .par_chunks_mut(rows)
            .zip(out.depth.par_chunks_mut(rows))
            .zip(out.color.par_chunks_mut(rows))
            .enumerate()
            .map(|(b, ((t, depth), color))| {
                let tris = &list[offsets[b] as usize..offsets[b + 1] as usize];
                let band = Band {
                    surface,
                    camera,
                    bound,
                    y0: b as u32 * BAND,
                    width: w,
                };
                band.draw(tris, &boxes, t, depth, color)
            })
            .collect();
        for (hits, tests) in counts {
            out.hits += hits;
            out.tests += tests;
        }
        Ok(out)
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

    /// The index of pixel (i, j), when it is in the image.
    #[inline]
    fn index(&self, i: u32, j: u32) -> Option<usize> {
        (i < self.width && j < self.height).then(|| j as usize * self.width as usize + i as usize)
    }

    /// The surface's depth at pixel (column `i`, row `j`): the distance along the pixel's
    /// unit ray direction from its start ([`Camera::ray`]'s p) to the nearest triangle;
    /// ∞ where no triangle is hit (and outside the image). Volume methods integrate the
    /// pixel's ray over [0, t) only.
    #[inline]
    #[must_use]
    pub fn t(&self, i: u32, j: u32) -> f64 {
        self.index(i, j)
            .and_then(|k| self.t.get(k).copied())
            .unwrap_or(f64::INFINITY)
    }

    /// The same hit as [`DepthBuffer::t`] in view depth: the distance along the camera's
    /// forward axis from the eye (orthographic: from the plane through the eye), as
    /// [`Camera::project`] measures it; ∞ where no triangle is hit.
    #[inline]
    #[must_use]
    pub fn depth(&self, i: u32, j: u32) -> f64 {
        self.index(i, j)
            .and_then(|k| self.depth.get(k).copied())
            .unwrap_or(f64::INFINITY)
    }

    /// The shaded colour (premultiplied, A = 1) at pixel (i, j), `None` where no triangle is
    /// hit.
    #[must_use]
    pub fn color(&self, i: u32, j: u32) -> Option<[f64; 3]> {
        let k = self.index(i, j)?;
        self.t
            .get(k)
            .is_some_and(|t| t.is_finite())
            .then(|| self.color.get(k).copied())
            .flatten()
    }

    /// Every pixel's [`DepthBuffer::t`], row after row from the top.
    #[must_use]
    pub fn ts(&self) -> &[f64] {
        &self.t
    }

    /// Every pixel's [`DepthBuffer::depth`], row after row from the top.
    #[must_use]
    pub fn depths(&self) -> &[f64] {
        &self.depth
    }

    /// Pixels where a triangle is hit.
    #[must_use]
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// Pixel–triangle pairs tested.
    #[must_use]
    pub fn tests(&self) -> u64 {
        self.tests
    }

    /// Bytes held on the heap.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        8 * (self.t.capacity() + self.depth.capacity()) + 24 * self.color.capacity()
    }

    /// Composites the volume `image` over the surface: at every pixel where a triangle is
    /// hit, `out = vol + (1 − vol.A)·surf` (premultiplied; A becomes 1). Other pixels are
    /// not touched.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] when the image is not the buffer's size.
    pub fn composite_under(&self, image: &mut Image) -> Result<(), RenderError> {
        if (image.width(), image.height()) != (self.width, self.height) {
            return Err(RenderError::BadOptions(format!(
                "a {}×{} image over a {}×{} depth buffer",
                image.width(),
                image.height(),
                self.width,
                self.height
            )));
        }
        image
            .pixels_mut()
            .par_iter_mut()
            .zip(self.t.par_iter().zip(&self.color))
            .for_each(|(px, (t, c))| {
                if t.is_finite() {
                    let clear = 1.0 - f64::from(px[3]);
                    for k in 0..3 {
                        px[k] = (f64::from(px[k]) + clear * c[k]) as f32;
                    }
                    px[3] = 1.0;
                }
            });
        Ok(())
    }
}

/// The pixels whose centres triangle `x` may cover ([`Camera::triangle_pixels`]), or
/// `None` when it lies wholly behind the rays' starts: every ray point at t > 0 lies in
/// front of the eye (plane), so such a triangle is never hit.
fn pixel_box(camera: &Camera, x: [[f64; 3]; 3]) -> Option<[u32; 4]> {
    if x.iter().all(|&p| camera.project(p).2 < 0.0) {
        return None;
    }
    camera.triangle_pixels(x)
}

/// The triangles whose box meets each band of rows, in index order: CSR offsets and
/// triangle indices.
fn bin(boxes: &[Option<[u32; 4]>], bands: u32) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; bands as usize + 1];
    let range = |b: &[u32; 4]| (b[1] / BAND)..=(b[3] / BAND).min(bands.saturating_sub(1));
    for b in boxes.iter().flatten() {
        for band in range(b) {
            offsets[band as usize + 1] += 1;
        }
    }
    for k in 0..bands as usize {
        offsets[k + 1] += offsets[k];
    }
    let mut next = offsets.clone();
    let mut list = vec![0u32; offsets[bands as usize] as usize];
    for (t, b) in boxes.iter().enumerate() {
        let Some(b) = b else { continue };
        for band in range(b) {
            list[next[band as usize] as usize] = t as u32;
            next[band as usize] += 1;
        }
    }
    (offsets, list)
}

/// One pixel's ray: its two points, q − p and the unit direction.
struct Ray {
    p: [f64; 3],
    q: [f64; 3],
    d: [f64; 3],
    dir: [f64; 3],
}

/// One band of rows being drawn.
struct Band<'a> {
    surface: &'a OpaqueSurface,
    camera: &'a Camera,
    /// The frame's static orient3d error bound.
    bound: f64,
    /// Its first row.
    y0: u32,
    width: u32,
}

impl Band<'_> {
    /// Tests triangles `tris` (in index order) against the band's pixels inside their
    /// `boxes`, writes the nearest hits' depths and colours; returns (hits, tests).
    fn draw(
        &self,
        tris: &[u32],
        boxes: &[Option<[u32; 4]>],
        t: &mut [f64],
        depth: &mut [f64],
        color: &mut [[f64; 3]],
    ) -> (u64, u64) {
        let w = self.width;
        let rows = (t.len() / w as usize) as u32;
        let rays: Vec<Ray> = (0..rows * w)
            .map(|k| {
                let (p, q) = self.camera.ray(k % w, self.y0 + k / w);
                let d = sub(q, p);
                let n = norm(d);
                Ray {
                    p,
                    q,
                    d,
                    dir: d.map(|x| x / n),
                }
            })
            .collect();
        let mut best = vec![NONE; rays.len()];
        let mut tests = 0u64;
        for &k in tris {
            let Some([c0, r0, c1, r1]) = boxes[k as usize] else {
                continue;
            };
            let (j0, j1) = (r0.max(self.y0), r1.min(self.y0 + rows - 1));
            for j in j0..=j1 {
                for i in c0..=c1 {
                    let px = ((j - self.y0) * w + i) as usize;
                    tests += 1;
                    if let Some(th) = self.hit(&rays[px], k) {
                        if th < t[px] {
                            t[px] = th;
                            best[px] = k;
                        }
                    }
                }
            }
        }
        let (_, _, fwd) = self.camera.basis();
        let [r, g, b] = self.surface.color;
        let mut hits = 0;
        for (px, &k) in best.iter().enumerate() {
            if k == NONE {
                continue;
            }
            hits += 1;
            let dir = rays[px].dir;
            depth[px] = t[px] * dot(dir, fwd);
            let shade = 0.2 + 0.8 * dot(self.surface.normals[k as usize], dir).abs();
            color[px] = [r * shade, g * shade, b * shade];
        }
        (hits, tests)
    }

    /// Where `ray` meets triangle `k` at t > 0, if it does (module docs: the exact edge
    /// tests, then the barycentric blend).
    #[inline]
    fn hit(&self, ray: &Ray, k: u32) -> Option<f64> {
        let surface = &self.surface.surface;
        let ids = surface.triangles()[k as usize];
        let [pa, pb, pc] = ids.map(|v| surface.points()[v as usize]);
        let (va, vb, vc) = (sub(pa, ray.p), sub(pb, ray.p), sub(pc, ray.p));
        let side = |x: [f64; 3], y: [f64; 3], ax: [f64; 3], ay: [f64; 3], e: [u32; 2]| {
            let v = det(ray.d, x, y);
            if v.abs() > self.bound {
                v
            } else {
                side_exact([ray.p, ray.q, ax, ay], e, v)
            }
        };
        let s_ab = side(va, vb, pa, pb, [ids[0], ids[1]]);
        let s_bc = side(vb, vc, pb, pc, [ids[1], ids[2]]);
        if (s_ab > 0.0) != (s_bc > 0.0) {
            return None;
        }
        let s_ca = side(vc, va, pc, pa, [ids[2], ids[0]]);
        if (s_ab > 0.0) != (s_ca > 0.0) {
            return None;
        }
        // (Summed in the numerator's order, so that a face-on triangle's hit is exact where
        // its offset from p is.)
        let wsum = s_bc + s_ca + s_ab;
        let x: [f64; 3] =
            std::array::from_fn(|m| (s_bc * va[m] + s_ca * vb[m] + s_ab * vc[m]) / wsum);
        let t = dot(x, ray.dir);
        (t > 0.0 && t.is_finite()).then_some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;

    fn camera(eye: [f64; 3], projection: Projection, w: u32, h: u32) -> Camera {
        Camera::new(eye, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], projection, w, h).expect("camera")
    }

    /// A square [−1, 1]² at height z, split along a diagonal.
    fn square(z: f64) -> OpaqueSurface {
        let (a, b, c, d) = (
            [-1.0, -1.0, z],
            [1.0, -1.0, z],
            [1.0, 1.0, z],
            [-1.0, 1.0, z],
        );
        OpaqueSurface::from_triangles(&[[a, b, c], [a, c, d]], [1.0, 0.5, 0.25]).expect("square")
    }

    /// Every centre inside the square is hit exactly once, also those on the diagonal the
    /// two triangles share (decided by the symbolic perturbation), and none outside.
    #[test]
    fn a_split_square_has_no_crack_on_its_diagonal() {
        // 8×8 pixels over 2×2 world units: pixel centres at ±(k + ½)/4, the diagonal x = y
        // passes through 8 of them.
        let cam = camera(
            [0.0, 0.0, 5.0],
            Projection::Orthographic { height: 2.0 },
            8,
            8,
        );
        let d = DepthBuffer::new(&square(1.0), &cam).expect("buffer");
        assert_eq!(d.hits(), 64);
        assert!(d.ts().iter().all(|&t| t == 4.0), "{:?}", d.ts());
        // Face-on: the colour as given.
        assert_eq!(d.color(3, 3), Some([1.0, 0.5, 0.25]));
        // Larger view: the square's 4×4 centres of 16×16 (here 8 of them per row).
        let cam = camera(
            [0.0, 0.0, 5.0],
            Projection::Orthographic { height: 4.0 },
            16,
            16,
        );
        let d = DepthBuffer::new(&square(0.5), &cam).expect("buffer");
        assert_eq!(d.hits(), 64);
        assert_eq!(d.t(0, 0), f64::INFINITY);
        assert_eq!(d.color(0, 0), None);
    }

    /// The nearest of two overlapping surfaces wins, a triangle behind an orthographic ray
    /// start is not drawn, and the view depth of a perspective hit is its t times the
    /// cosine to the forward axis.
    #[test]
    fn the_nearest_hit_in_front_of_the_start_wins() {
        let (a, b, c) = ([-30.0, -30.0, 0.0], [30.0, -30.0, 0.0], [0.0, 30.0, 0.0]);
        let lift = |p: [f64; 3], z: f64| [p[0], p[1], z];
        let s = OpaqueSurface::from_triangles(
            &[
                [a, b, c],
                [lift(a, 1.0), lift(b, 1.0), lift(c, 1.0)],
                [lift(a, 7.0), lift(b, 7.0), lift(c, 7.0)],
            ],
            [1.0; 3],
        )
        .expect("surface");
        let ortho = camera(
            [0.0, 0.0, 5.0],
            Projection::Orthographic { height: 1.0 },
            4,
            4,
        );
        let d = DepthBuffer::new(&s, &ortho).expect("buffer");
        assert!(d.ts().iter().all(|&t| t == 4.0));
        assert_eq!(d.depths(), d.ts());
        let persp = camera(
            [0.0, 0.0, 5.0],
            Projection::Perspective { fov_deg: 40.0 },
            6,
            5,
        );
        let d = DepthBuffer::new(&s, &persp).expect("buffer");
        for j in 0..5 {
            for i in 0..6 {
                let (p, q) = persp.ray(i, j);
                let dir = sub(q, p).map(|x| x / norm(sub(q, p)));
                assert!((d.t(i, j) * -dir[2] - 4.0).abs() < 1e-12);
                assert!((d.depth(i, j) - 4.0).abs() < 1e-12);
                // Shading: |n·d| = |d_z|.
                let shade = 0.2 + 0.8 * dir[2].abs();
                let c = d.color(i, j).expect("hit");
                assert!((c[0] - shade).abs() < 1e-15);
            }
        }
    }

    /// A triangle through the eye's plane of a perspective camera is tested at every
    /// pixel; one wholly behind the eye never shows.
    #[test]
    fn triangles_crossing_behind_a_perspective_eye_are_clipped_by_t() {
        let persp = camera(
            [0.0, 0.0, 5.0],
            Projection::Perspective { fov_deg: 60.0 },
            9,
            9,
        );
        // A floor under the eye reaching from far in front to far behind it.
        let floor = OpaqueSurface::from_triangles(
            &[[[-50.0, -1.0, -50.0], [50.0, -1.0, -50.0], [0.0, -1.0, 60.0]]],
            [1.0; 3],
        )
        .expect("floor");
        let d = DepthBuffer::new(&floor, &persp).expect("buffer");
        // The lower rows look down at it, the upper ones miss it.
        assert!(d.t(4, 8).is_finite());
        assert!(d.t(4, 0).is_infinite());
        assert!(d.tests() >= 81);
        let behind = OpaqueSurface::from_triangles(
            &[[[-5.0, -5.0, 8.0], [5.0, -5.0, 8.0], [0.0, 5.0, 8.0]]],
            [1.0; 3],
        )
        .expect("behind");
        let d = DepthBuffer::new(&behind, &persp).expect("buffer");
        assert_eq!((d.hits(), d.tests()), (0, 0));
    }

    /// The buffer is the same bits at any thread count (ties go to the lower index).
    #[test]
    fn the_buffer_is_the_same_at_any_thread_count() {
        let mut rng = tetvis_mesh::random::SplitMix64::new(5);
        let mut u = || rng.next_u64() as f64 / u64::MAX as f64;
        let tris: Vec<[[f64; 3]; 3]> = (0..300)
            .map(|_| {
                let o = [4.0 * u() - 2.0, 4.0 * u() - 2.0, 2.0 * u() - 1.0];
                std::array::from_fn(|_| [o[0] + u() - 0.5, o[1] + u() - 0.5, o[2] + u() - 0.5])
            })
            .collect();
        let s = OpaqueSurface::from_triangles(&tris, [0.3, 0.6, 0.9]).expect("surface");
        let cam = camera(
            [1.0, 2.0, 6.0],
            Projection::Perspective { fov_deg: 45.0 },
            57,
            41,
        );
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| DepthBuffer::new(&s, &cam).expect("buffer"))
        };
        let one = run(1);
        assert!(one.hits() > 100);
        assert!(one == run(3));
    }

    #[test]
    fn bad_surfaces_are_refused() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(OpaqueSurface::from_triangles(&[tri], [0.5, -0.1, 0.0]).is_err());
        assert!(OpaqueSurface::from_triangles(&[tri], [f64::NAN, 0.0, 0.0]).is_err());
        assert!(OpaqueSurface::from_triangles(&[], [0.5; 3]).is_err());
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let e = OpaqueSurface::from_triangles(&[flat], [0.5; 3]).expect_err("degenerate");
        assert!(e.to_string().contains("degenerate"), "{e}");
        let far = [[1e300, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(OpaqueSurface::from_triangles(&[far], [0.5; 3]).is_err());
        let inf = [[f64::INFINITY, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(OpaqueSurface::from_triangles(&[inf], [0.5; 3]).is_err());
    }
}
