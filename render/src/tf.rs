//! Piecewise-linear functions of one scalar ([`Pwl`]) and the optical [`Material`] they make.
//!
//! Every transfer function in tetvis is piecewise linear in its scalar, so that the segment
//! integrals of [`crate::optics`] can split a segment at the control points and integrate each
//! piece exactly (Williams, Max, Stein 1998). The control points are kept exactly as given; they
//! are never resampled.

use crate::RenderError;

/// A piecewise-linear function from a scalar to `N` values, constant beyond its first and
/// last control points. The abscissae are finite and strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct Pwl<const N: usize> {
    xs: Vec<f64>,
    ys: Vec<[f64; N]>,
}

impl<const N: usize> Pwl<N> {
    /// Makes a function from its control points.
    ///
    /// # Errors
    /// [`RenderError::BadTransferFunction`] when there are no points, the lengths differ, a
    /// value is not finite, or the abscissae are not strictly increasing.
    pub fn new(xs: Vec<f64>, ys: Vec<[f64; N]>) -> Result<Self, RenderError> {
        if xs.is_empty() {
            return Err(RenderError::BadTransferFunction("no control points".into()));
        }
        if xs.len() != ys.len() {
            return Err(RenderError::BadTransferFunction(format!(
                "{} abscissae but {} values",
                xs.len(),
                ys.len()
            )));
        }
        if let Some(i) = xs.iter().position(|x| !x.is_finite()) {
            return Err(RenderError::BadTransferFunction(format!(
                "control point {i} has a non-finite abscissa"
            )));
        }
        if let Some(i) = ys.iter().position(|y| y.iter().any(|v| !v.is_finite())) {
            return Err(RenderError::BadTransferFunction(format!(
                "control point {i} has a non-finite value"
            )));
        }
        if let Some(i) = xs.windows(2).position(|w| w[0] >= w[1]) {
            return Err(RenderError::BadTransferFunction(format!(
                "control points {i} and {} are not in increasing order ({} then {})",
                i + 1,
                xs[i],
                xs[i + 1]
            )));
        }
        Ok(Self { xs, ys })
    }

    /// A constant function.
    #[must_use]
    pub fn constant(y: [f64; N]) -> Self {
        Self {
            xs: vec![0.0],
            ys: vec![y],
        }
    }

    /// The abscissae of the control points (strictly increasing).
    #[must_use]
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// The values at the control points.
    #[must_use]
    pub fn ys(&self) -> &[[f64; N]] {
        &self.ys
    }

    /// The value at `x` (linear between control points, constant beyond them). A NaN `x`
    /// gives the first value.
    #[must_use]
    pub fn eval(&self, x: f64) -> [f64; N] {
        let n = self.xs.len();
        // partition_point: the number of control points with xs < x ... <= x.
        let k = self.xs.partition_point(|&v| v <= x);
        if k == 0 {
            return self.ys[0];
        }
        if k == n {
            return self.ys[n - 1];
        }
        let (x0, x1) = (self.xs[k - 1], self.xs[k]);
        let w = (x - x0) / (x1 - x0);
        let (y0, y1) = (self.ys[k - 1], self.ys[k]);
        std::array::from_fn(|c| y0[c] + w * (y1[c] - y0[c]))
    }

    /// The same function with its abscissae mapped affinely from `[from[0], from[1]]` onto
    /// `[to[0], to[1]]` (ParaView rescales presets to the data range this way).
    ///
    /// # Errors
    /// [`RenderError::BadTransferFunction`] when a range is empty or reversed or the
    /// result is not strictly increasing (a range too narrow for f64).
    pub fn rescaled(&self, from: [f64; 2], to: [f64; 2]) -> Result<Self, RenderError> {
        if from[1].partial_cmp(&from[0]) != Some(std::cmp::Ordering::Greater)
            || to[1].partial_cmp(&to[0]) != Some(std::cmp::Ordering::Greater)
        {
            return Err(RenderError::BadTransferFunction(format!(
                "cannot rescale [{}, {}] onto [{}, {}]",
                from[0], from[1], to[0], to[1]
            )));
        }
        let s = (to[1] - to[0]) / (from[1] - from[0]);
        let xs = self.xs.iter().map(|x| to[0] + (x - from[0]) * s).collect();
        Self::new(xs, self.ys.clone())
    }
}

/// What the fields become optically, per unit length along a ray.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// The seed paper's density emitter with one material: glow `glow·ρ` (RGB) and
    /// extinction `absorb·ρ` per unit length, where ρ is the density field. `absorb` may be
    /// 0 (pure emission); `glow` may be 0 (pure absorption).
    Constant {
        /// Emitted energy per unit length per unit density, per channel (C).
        glow: [f64; 3],
        /// Optical density per unit length per unit density (τ).
        absorb: f64,
    },
    /// Transfer functions: luminance `L = color(s_c)` and extinction
    /// `κ = absorb · opacity(s_o)`, so that the glow per unit length is `L·κ`. `s_c` is the
    /// colour field (the density field when there is none) and `s_o` the opacity field (the
    /// density field when there is none). Both functions are piecewise linear in their
    /// scalar; opacity values are clamped to be ≥ 0 by the constructor of the caller.
    Transfer {
        /// Luminance (RGB) against the colour scalar.
        color: Pwl<3>,
        /// Opacity per unit length against the opacity scalar (≥ 0).
        opacity: Pwl<1>,
        /// Scale from opacity to extinction per unit length (1 / ParaView's unit distance).
        absorb: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pwl_eval_is_linear_between_points_and_constant_beyond() {
        let f = Pwl::new(vec![0.0, 1.0, 3.0], vec![[0.0], [2.0], [0.0]]).expect("valid");
        assert_eq!(f.eval(-1.0), [0.0]);
        assert_eq!(f.eval(0.5), [1.0]);
        assert_eq!(f.eval(1.0), [2.0]);
        assert_eq!(f.eval(2.0), [1.0]);
        assert_eq!(f.eval(9.0), [0.0]);
        assert_eq!(f.eval(f64::NAN), [0.0]);
    }

    #[test]
    fn pwl_rejects_bad_points() {
        assert!(Pwl::<1>::new(vec![], vec![]).is_err());
        assert!(Pwl::new(vec![0.0, 0.0], vec![[0.0], [1.0]]).is_err());
        assert!(Pwl::new(vec![0.0, f64::NAN], vec![[0.0], [1.0]]).is_err());
        assert!(Pwl::new(vec![0.0], vec![[f64::INFINITY]]).is_err());
        assert!(Pwl::new(vec![0.0, 1.0], vec![[0.0]]).is_err());
    }

    #[test]
    fn rescale_maps_the_range() {
        let f = Pwl::new(vec![0.0, 1.0], vec![[0.0], [1.0]]).expect("valid");
        let g = f.rescaled([0.0, 1.0], [10.0, 20.0]).expect("valid");
        assert_eq!(g.xs(), &[10.0, 20.0]);
        assert_eq!(g.eval(15.0), [0.5]);
        assert!(f.rescaled([1.0, 1.0], [0.0, 1.0]).is_err());
    }
}
