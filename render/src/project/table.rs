//! The seed paper's 1D exponential texture ([`PtExp::Table`](super::PtExp::Table)):
//! absorption 1 − T as a table over optical depth D ∈ [0, [`D_MAX`]], linearly interpolated.
//!
//! The table holds 1 − e^{−Dₖ} (from `expm1`) at Dₖ = k·h, h = D_MAX/(N − 1), so thin
//! segments keep their relative precision (1 − T ≈ D·(1 − e^{−h})/h on the first entry).
//! Linear interpolation of e^{−D} errs by at most h²/8 (the second derivative is ≤ 1),
//! beyond D_MAX the table's last entry stands (T = e^{−16} ≈ 1.1e-7 instead of less).

use crate::RenderError;

/// The optical depth the table spans.
pub(crate) const D_MAX: f64 = 16.0;

/// The most entries a table may have (as [`PtExp`](super::PtExp)'s parser allows).
pub(crate) const MAX_ENTRIES: u32 = 1 << 24;

/// 1 − e^{−D} tabulated.
#[derive(Clone, Debug)]
pub(crate) struct ExpTable {
    absorbed: Vec<f64>,
    inv_h: f64,
    last: f64,
}

impl ExpTable {
    /// A table of `entries` values.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for fewer than 2 or more than [`MAX_ENTRIES`] entries.
    pub(crate) fn new(entries: u32) -> Result<Self, RenderError> {
        if !(2..=MAX_ENTRIES).contains(&entries) {
            return Err(RenderError::BadOptions(format!(
                "a PT exponential table needs 2 to {MAX_ENTRIES} entries, got {entries}"
            )));
        }
        let h = D_MAX / f64::from(entries - 1);
        let absorbed: Vec<f64> = (0..entries)
            .map(|k| -(-(f64::from(k) * h)).exp_m1())
            .collect();
        let last = absorbed[absorbed.len() - 1];
        Ok(Self {
            absorbed,
            inv_h: 1.0 / h,
            last,
        })
    }

    /// 1 − T for optical depth `d` (negative or NaN counts as 0).
    #[inline]
    pub(crate) fn absorbed(&self, d: f64) -> f64 {
        let u = d * self.inv_h;
        if u.is_nan() || u <= 0.0 {
            return 0.0;
        }
        let n = self.absorbed.len();
        if u >= (n - 1) as f64 {
            return self.last;
        }
        let k = (u as usize).min(n - 2);
        let f = u - k as f64;
        self.absorbed[k] + f * (self.absorbed[k + 1] - self.absorbed[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_error_is_within_h_squared_over_eight() {
        for n in [2u32, 16, 256, 4096] {
            let t = ExpTable::new(n).expect("table");
            let h = D_MAX / f64::from(n - 1);
            let mut worst = 0.0f64;
            for k in 0..20_000 {
                let d = f64::from(k) * 20.0 / 20_000.0;
                let exact = if d <= D_MAX {
                    -(-d).exp_m1()
                } else {
                    -(-D_MAX).exp_m1()
                };
                worst = worst.max((t.absorbed(d) - exact).abs());
            }
            assert!(worst <= h * h / 8.0 + 1e-15, "{n}: {worst}");
        }
        let t = ExpTable::new(256).expect("table");
        assert_eq!(t.absorbed(f64::NAN), 0.0);
        assert_eq!(t.absorbed(-1.0), 0.0);
        assert_eq!(t.absorbed(f64::INFINITY), t.last);
        assert!(ExpTable::new(1).is_err() && ExpTable::new(MAX_ENTRIES + 1).is_err());
        // Thin segments keep relative precision.
        let d = 1e-12;
        assert!((t.absorbed(d) / d - 1.0).abs() < 0.05);
    }
}
