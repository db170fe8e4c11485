//! Views: where the viewer is, and the one exact question every sort asks of it: which side
//! of a plane the viewer sees.

use tetvis_mesh::predicates::{check_domain, orient3d, orient_direction, Orientation};

use crate::SortError;

/// A viewer.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum View {
    /// A pinhole at `eye`, inside or outside the mesh.
    Perspective {
        /// The eye position.
        eye: [f64; 3],
    },
    /// A viewer at infinity looking along `direction` (from the viewer into the scene).
    Orthographic {
        /// The viewing direction; any nonzero length.
        direction: [f64; 3],
    },
}

/// Which end of an order is drawn first.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Direction {
    /// Farthest cells first (the order for "over" compositing). The default.
    #[default]
    BackToFront,
    /// Nearest cells first (for "under" compositing and early termination).
    FrontToBack,
}

impl View {
    /// Checks that the view is usable: finite coordinates, a nonzero direction, and values in
    /// the range where the exact predicates cannot overflow (0 or magnitudes in
    /// [2⁻¹⁴², 2²⁰¹]: `tetvis_mesh::predicates::check_domain`).
    ///
    /// # Errors
    /// [`SortError::BadView`] naming the problem.
    pub fn validate(&self) -> Result<(), SortError> {
        let (what, v) = match self {
            Self::Perspective { eye } => ("eye", eye),
            Self::Orthographic { direction } => ("direction", direction),
        };
        if v.iter().any(|x| !x.is_finite()) {
            return Err(SortError::BadView {
                reason: format!("the {what} {v:?} is not finite"),
            });
        }
        if v.iter().any(|&x| check_domain(x).is_err()) {
            return Err(SortError::BadView {
                reason: format!(
                    "the {what} {v:?} has a coordinate outside 0 or [2^-142, 2^201], where \
                     exact predicates could overflow"
                ),
            });
        }
        if matches!(self, Self::Orthographic { .. }) && v.iter().all(|&x| x == 0.0) {
            return Err(SortError::BadView {
                reason: "the direction is the zero vector".into(),
            });
        }
        Ok(())
    }

    /// The side of the oriented plane through a, b and c that the viewer is on, exactly: the
    /// sign `orient3d(a, b, c, x)` has for points x on the viewer's side. For an orthographic
    /// viewer that is the side the direction points *away from*. [`Orientation::Zero`] when
    /// the eye lies on the plane, or the direction is parallel to it: the viewer sees the
    /// plane edge-on, and it gives no constraint.
    #[inline]
    #[must_use]
    pub fn side(&self, a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Orientation {
        match self {
            Self::Perspective { eye } => orient3d(a, b, c, *eye),
            Self::Orthographic { direction } => orient_direction(a, b, c, *direction).reversed(),
        }
    }

    /// A depth for coarse ordering, larger for farther: the squared distance to the eye, or
    /// the coordinate along the direction. It is a floating-point estimate, never used for an
    /// exact decision.
    #[inline]
    #[must_use]
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        match self {
            Self::Perspective { eye } => {
                let d = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            }
            Self::Orthographic { direction: v } => p[0] * v[0] + p[1] * v[1] + p[2] * v[2],
        }
    }
}

/// The eye of the fixed camera the VTK comparison scripts use (`scripts/`): looking at the centre
/// of `bounds` from the direction (0.35, −0.55, 1), far enough that the bounding sphere fills a 30°
/// view angle, turned by `azimuth_deg` degrees about the y axis through the centre (VTK's
/// `Azimuth`). For benchmarks that compare with VTK.
#[must_use]
pub fn peer_camera_eye(bounds: &tetvis_mesh::Bounds, azimuth_deg: f64) -> [f64; 3] {
    let (lo, hi) = (bounds.min, bounds.max);
    let c: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let r = 0.5 * (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let dir = [0.35, -0.55, 1.0f64];
    let n = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
    let d = r / 15f64.to_radians().sin();
    let v: [f64; 3] = std::array::from_fn(|k| d * dir[k] / n);
    let (s, co) = azimuth_deg.to_radians().sin_cos();
    [
        c[0] + co * v[0] + s * v[2],
        c[1] + v[1],
        c[2] - s * v[0] + co * v[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: [f64; 3] = [0.0, 0.0, 0.0];
    const B: [f64; 3] = [1.0, 0.0, 0.0];
    const C: [f64; 3] = [0.0, 1.0, 0.0];

    #[test]
    fn perspective_and_orthographic_agree_on_the_side() {
        // The plane z = 0 with normal +z (orient3d positive above it).
        let above = View::Perspective {
            eye: [0.3, 0.2, 5.0],
        };
        assert_eq!(above.side(A, B, C), Orientation::Positive);
        // Looking down (−z) from above: the same side.
        let down = View::Orthographic {
            direction: [0.1, 0.0, -1.0],
        };
        assert_eq!(down.side(A, B, C), Orientation::Positive);
        let up = View::Orthographic {
            direction: [0.0, 0.0, 2.0],
        };
        assert_eq!(up.side(A, B, C), Orientation::Negative);
        let edge_on = View::Orthographic {
            direction: [1.0, 1.0, 0.0],
        };
        assert_eq!(edge_on.side(A, B, C), Orientation::Zero);
        let on_plane = View::Perspective {
            eye: [7.0, -3.0, 0.0],
        };
        assert_eq!(on_plane.side(A, B, C), Orientation::Zero);
    }

    #[test]
    fn bad_views_are_named() {
        let e = View::Orthographic {
            direction: [0.0; 3],
        }
        .validate();
        assert!(matches!(e, Err(SortError::BadView { reason: m }) if m.contains("zero")));
        let e = View::Perspective {
            eye: [f64::NAN, 0.0, 0.0],
        }
        .validate();
        assert!(matches!(e, Err(SortError::BadView { reason: m }) if m.contains("not finite")));
        assert!(View::Perspective {
            eye: [1e300, 0.0, 0.0]
        }
        .validate()
        .is_err());
        assert!(View::Perspective {
            eye: [0.0, -2.5, 1e-9]
        }
        .validate()
        .is_ok());
    }
}
