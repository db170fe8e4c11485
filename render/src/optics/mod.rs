//! TEMPORARY minimal optics for the lead's ray-caster development; replaced by wt-optics.
#![allow(missing_docs)]
use crate::tf::Material;
use crate::RenderError;

#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Segment {
    pub emitted: [f64; 3],
    pub transmittance: f64,
}
impl Segment {
    pub const EMPTY: Segment = Segment { emitted: [0.0; 3], transmittance: 1.0 };
    pub fn then(self, b: Segment) -> Segment {
        Segment {
            emitted: std::array::from_fn(|k| self.emitted[k] + self.transmittance * b.emitted[k]),
            transmittance: self.transmittance * b.transmittance,
        }
    }
}
pub fn phi1(x: f64) -> f64 {
    if x.abs() < 1e-4 { 1.0 - x / 2.0 + x * x / 6.0 } else { -(-x).exp_m1() / x }
}
pub fn constant(glow: [f64; 3], kappa: f64, len: f64) -> Segment {
    let x = kappa * len;
    let f = len * phi1(x);
    Segment { emitted: glow.map(|g| g * f), transmittance: (-x).exp() }
}
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Integration { Exact, PsiTable, PreIntegrated, Moreland }
pub struct SegmentIntegrator { glow: [f64; 3], absorb: f64 }
impl SegmentIntegrator {
    pub fn new(m: &Material, _i: Integration, _s: bool, _r: [f64; 2], _l: f64) -> Result<Self, RenderError> {
        match m { Material::Constant { glow, absorb } => Ok(Self { glow: *glow, absorb: *absorb }), _ => Err(RenderError::BadMapping("tmp".into())) }
    }
    #[inline]
    pub fn segment(&self, so: [f64; 2], _sc: [f64; 2], len: f64) -> Segment {
        let r = 0.5 * (so[0].max(0.0) + so[1].max(0.0));
        constant(self.glow.map(|g| g * r), self.absorb * r, len)
    }
    pub fn point(&self, so: f64, _sc: f64) -> ([f64; 3], f64) {
        let r = so.max(0.0);
        (self.glow.map(|g| g * r), self.absorb * r)
    }
    pub fn is_empty_over(&self, _lo: f64, hi: f64) -> bool { hi <= 0.0 }
}
impl SegmentIntegrator { pub fn heap_bytes(&self) -> usize { 0 } }
impl std::str::FromStr for Integration {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s { "exact" => Ok(Self::Exact), "psi-table" => Ok(Self::PsiTable), "preintegrated" => Ok(Self::PreIntegrated), "moreland" => Ok(Self::Moreland), _ => Err(format!("unknown integration {s}")) }
    }
}
impl std::fmt::Display for Integration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { write!(f, "{}", match self { Self::Exact => "exact", Self::PsiTable => "psi-table", Self::PreIntegrated => "preintegrated", Self::Moreland => "moreland" }) }
}
