//! TEMPORARY minimal mapping for the lead; replaced by wt-mapimg.
#![allow(missing_docs)]
use crate::tf::Material;
use crate::RenderError;
use std::borrow::Cow;
use tetvis_mesh::TetMesh;
pub struct Mapping { pub density: String, pub color_field: Option<String>, pub opacity_field: Option<String>, pub material: Material }
pub enum Scalar<'m> { Point(Cow<'m, [f32]>), Cell(Cow<'m, [f32]>) }
impl Scalar<'_> {
    pub fn range(&self) -> [f64; 2] {
        let v = match self { Scalar::Point(v) | Scalar::Cell(v) => v };
        let mut r = [f64::INFINITY, f64::NEG_INFINITY];
        for &x in v.iter() { r[0] = r[0].min(f64::from(x)); r[1] = r[1].max(f64::from(x)); }
        r
    }
}
pub struct Resolved<'m> { pub opacity: Scalar<'m>, pub color: Scalar<'m>, pub material: Material, pub same_scalar: bool }
impl Mapping {
    pub fn constant(density: &str, glow: [f64; 3], absorb: f64) -> Result<Self, RenderError> {
        Ok(Self { density: density.into(), color_field: None, opacity_field: None, material: Material::Constant { glow, absorb } })
    }
    pub fn resolve<'m>(&self, mesh: &'m TetMesh) -> Result<Resolved<'m>, RenderError> {
        let f = mesh.point_data().get(&self.density).ok_or_else(|| RenderError::BadMapping("no field".into()))?;
        Ok(Resolved { opacity: Scalar::Point(Cow::Borrowed(f.values())), color: Scalar::Point(Cow::Borrowed(f.values())), material: self.material.clone(), same_scalar: true })
    }
}
pub struct Preset;
pub fn read_presets(_p: &std::path::Path) -> Result<Vec<Preset>, RenderError> { Err(RenderError::BadTransferFunction("presets arrive with wt-mapimg".into())) }
pub fn choose<'a>(p: &'a [Preset], _n: Option<&str>) -> Result<&'a Preset, RenderError> { p.first().ok_or_else(|| RenderError::BadTransferFunction("none".into())) }
impl Mapping {
    pub fn from_preset(_d: &str, _p: &Preset, _a: f64, _c: Option<&str>, _o: Option<&str>) -> Result<Self, RenderError> { Err(RenderError::BadTransferFunction("presets arrive with wt-mapimg".into())) }
}
