//! Exact floating-point expansion arithmetic (Shewchuk, "Adaptive precision floating-point
//! arithmetic and fast robust geometric predicates", 1997), for the few predicates `robust`
//! does not provide.
//!
//! An expansion is a sum of f64 components, nonoverlapping and in increasing magnitude, whose
//! exact sum is the value; its sign is the sign of its largest component. Products use
//! Dekker's split, so no fused multiply-add is needed. Valid for inputs in the range of the
//! module docs of [`super`] (no overflow or underflow).

/// x + y = a + b exactly, with x = fl(a + b).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    (x, (a - av) + (b - bv))
}

/// Splits a into hi + lo, each with at most 26 significant bits.
#[inline]
fn split(a: f64) -> (f64, f64) {
    const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
    let c = SPLITTER * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

/// x + y = a · b exactly, with x = fl(a · b).
#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let err = x - ah * bh - al * bh - ah * bl;
    (x, al * bl - err)
}

/// An exact value as an expansion.
#[derive(Clone, Debug, Default)]
pub(crate) struct Expansion(Vec<f64>);

impl Expansion {
    /// The exact difference a − b.
    pub(crate) fn diff(a: f64, b: f64) -> Self {
        let (x, y) = two_sum(a, -b);
        Self(vec![y, x]).zero_elim()
    }

    /// A single value.
    #[cfg(test)]
    pub(crate) fn from_f64(a: f64) -> Self {
        Self(vec![a]).zero_elim()
    }

    fn zero_elim(mut self) -> Self {
        self.0.retain(|&x| x != 0.0);
        self
    }

    /// The exact sum (Shewchuk's GROW-EXPANSION applied component by component).
    pub(crate) fn add(&self, other: &Self) -> Self {
        let mut e = self.0.clone();
        for &b in &other.0 {
            let mut q = b;
            let mut out = Vec::with_capacity(e.len() + 1);
            for &c in &e {
                let (x, y) = two_sum(q, c);
                if y != 0.0 {
                    out.push(y);
                }
                q = x;
            }
            if q != 0.0 {
                out.push(q);
            }
            e = out;
        }
        Self(e)
    }

    /// The exact negation.
    pub(crate) fn neg(&self) -> Self {
        Self(self.0.iter().map(|x| -x).collect())
    }

    /// The exact product by one f64 (SCALE-EXPANSION).
    pub(crate) fn scale(&self, b: f64) -> Self {
        let mut out = Vec::with_capacity(2 * self.0.len());
        let Some((&first, rest)) = self.0.split_first() else {
            return Self::default();
        };
        let (mut q, h) = two_product(first, b);
        if h != 0.0 {
            out.push(h);
        }
        for &e in rest {
            let (t1, t0) = two_product(e, b);
            let (s, h) = two_sum(q, t0);
            if h != 0.0 {
                out.push(h);
            }
            let (q2, h2) = two_sum(t1, s);
            if h2 != 0.0 {
                out.push(h2);
            }
            q = q2;
        }
        if q != 0.0 {
            out.push(q);
        }
        Self(out)
    }

    /// The exact product of two expansions.
    pub(crate) fn mul(&self, other: &Self) -> Self {
        let mut acc = Self::default();
        for &b in &other.0 {
            acc = acc.add(&self.scale(b));
        }
        acc
    }

    /// The sign of the exact value: −1, 0 or 1.
    pub(crate) fn sign(&self) -> i8 {
        match self.0.iter().rev().find(|&&x| x != 0.0) {
            Some(&x) if x > 0.0 => 1,
            Some(_) => -1,
            None => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_product_is_exact_on_large_mantissas() {
        let a = 1.0 + f64::EPSILON;
        let (x, y) = two_product(a, a);
        // (1 + ε)² = 1 + 2ε + ε², with ε² far below the ulp of 1 + 2ε.
        assert_eq!(x, 1.0 + 2.0 * f64::EPSILON);
        assert_eq!(y, f64::EPSILON * f64::EPSILON);
    }

    #[test]
    fn cancellation_keeps_the_tiny_remainder() {
        // (1 + ε) − 1 − ε = 0 exactly, and 1e100 + 1 − 1e100 = 1.
        let e = Expansion::diff(1.0 + f64::EPSILON, 1.0).add(&Expansion::from_f64(-f64::EPSILON));
        assert_eq!(e.sign(), 0);
        let big = Expansion::from_f64(1e100)
            .add(&Expansion::from_f64(1.0))
            .add(&Expansion::from_f64(-1e100));
        assert_eq!(big.sign(), 1);
        let p = Expansion::diff(3.0, 1.0).mul(&Expansion::diff(0.5, 2.0));
        assert_eq!(p.sign(), -1);
    }
}
