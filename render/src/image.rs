//! TEMPORARY minimal image for the lead; replaced by wt-mapimg.
#![allow(missing_docs)]
use crate::RenderError;
pub struct Image { w: u32, h: u32, px: Vec<[f32; 4]> }
impl Image {
    pub fn new(w: u32, h: u32) -> Result<Self, RenderError> { Ok(Self { w, h, px: vec![[0.0; 4]; (w * h) as usize] }) }
    pub fn width(&self) -> u32 { self.w }
    pub fn height(&self) -> u32 { self.h }
    pub fn pixels(&self) -> &[[f32; 4]] { &self.px }
    pub fn pixels_mut(&mut self) -> &mut [[f32; 4]] { &mut self.px }
    pub fn get(&self, i: u32, j: u32) -> [f32; 4] { self.px[(j * self.w + i) as usize] }
}
