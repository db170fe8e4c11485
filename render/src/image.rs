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
impl Image {
    pub fn write(&self, path: &std::path::Path, bg: [f32; 3], _exposure: Option<f64>) -> Result<(), RenderError> {
        let err = |e: String| RenderError::Write { path: path.to_path_buf(), reason: e };
        let f = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), self.w, self.h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| err(e.to_string()))?;
        let data: Vec<u8> = self.px.iter().flat_map(|p| {
            let t = 1.0 - p[3];
            [0, 1, 2].map(|k| ((p[k] + t * bg[k]).clamp(0.0, 1.0) * 255.0).round() as u8)
        }).collect();
        wr.write_image_data(&data).map_err(|e| err(e.to_string()))
    }
}
