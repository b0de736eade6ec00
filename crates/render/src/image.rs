//! The RGB picture type, PNG input/output and side-by-side composition.

use crate::color::{to_linear, to_srgb};
use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// An 8-bit sRGB picture, rows top to bottom, `3·width·height` bytes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels as `R, G, B` bytes, row-major from the top-left corner.
    pub rgb: Vec<u8>,
}

impl Image {
    /// A `width × height` picture filled with `color`.
    pub fn new(width: u32, height: u32, color: [u8; 3]) -> Image {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(3 * n);
        for _ in 0..n {
            rgb.extend_from_slice(&color);
        }
        Image { width, height, rgb }
    }

    /// Colour of pixel `(x, y)` (`x` to the right, `y` down).
    ///
    /// # Panics
    /// If the pixel is outside the picture.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}×{}",
            self.width,
            self.height
        );
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Set pixel `(x, y)`; pixels outside the picture are ignored.
    #[inline]
    pub fn set_pixel(&mut self, x: i64, y: i64, color: [u8; 3]) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        self.rgb[i..i + 3].copy_from_slice(&color);
    }

    /// Blend `color` over pixel `(x, y)` with opacity `alpha ∈ [0, 1]`, in linear light.
    /// Pixels outside the picture are ignored; `alpha ≥ 1` writes `color` exactly.
    #[inline]
    pub fn blend_pixel(&mut self, x: i64, y: i64, color: [u8; 3], alpha: f32) {
        if alpha <= 0.0
            || x < 0
            || y < 0
            || x >= i64::from(self.width)
            || y >= i64::from(self.height)
        {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        if alpha >= 1.0 {
            self.rgb[i..i + 3].copy_from_slice(&color);
            return;
        }
        let dst = to_linear([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]);
        let src = to_linear(color);
        let out = to_srgb([
            dst[0] + (src[0] - dst[0]) * alpha,
            dst[1] + (src[1] - dst[1]) * alpha,
            dst[2] + (src[2] - dst[2]) * alpha,
        ]);
        self.rgb[i..i + 3].copy_from_slice(&out);
    }

    /// Fill the rectangle `[x0, x1) × [y0, y1)` (clipped to the picture).
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: [u8; 3]) {
        let (x0, x1) = (x0.max(0), x1.min(i64::from(self.width)));
        let (y0, y1) = (y0.max(0), y1.min(i64::from(self.height)));
        for y in y0..y1 {
            for x in x0..x1 {
                self.set_pixel(x, y, color);
            }
        }
    }

    /// Copy `src` into this picture with its top-left corner at `(x, y)` (clipped).
    pub fn blit(&mut self, src: &Image, x: i64, y: i64) {
        for sy in 0..src.height {
            let ty = y + i64::from(sy);
            if ty < 0 || ty >= i64::from(self.height) {
                continue;
            }
            let sx0 = (-x).max(0);
            let sx1 = i64::from(src.width).min(i64::from(self.width) - x);
            if sx1 <= sx0 {
                continue;
            }
            let s = 3 * (sy as usize * src.width as usize + sx0 as usize);
            let len = 3 * (sx1 - sx0) as usize;
            let t = 3 * (ty as usize * self.width as usize + (x + sx0) as usize);
            self.rgb[t..t + len].copy_from_slice(&src.rgb[s..s + len]);
        }
    }

    /// Pictures side by side, left to right, centred vertically on a `background` canvas as
    /// tall as the tallest. An empty slice gives a 0×0 picture.
    pub fn hstack(images: &[Image], background: [u8; 3]) -> Image {
        let w = images.iter().map(|i| i.width).sum();
        let h = images.iter().map(|i| i.height).max().unwrap_or(0);
        let mut out = Image::new(w, h, background);
        let mut x = 0i64;
        for im in images {
            out.blit(im, x, i64::from((h - im.height) / 2));
            x += i64::from(im.width);
        }
        out
    }

    /// Pictures one above the other, top to bottom, centred horizontally on a `background`
    /// canvas as wide as the widest. An empty slice gives a 0×0 picture.
    pub fn vstack(images: &[Image], background: [u8; 3]) -> Image {
        let w = images.iter().map(|i| i.width).max().unwrap_or(0);
        let h = images.iter().map(|i| i.height).sum();
        let mut out = Image::new(w, h, background);
        let mut y = 0i64;
        for im in images {
            out.blit(im, i64::from((w - im.width) / 2), y);
            y += i64::from(im.height);
        }
        out
    }

    /// Encode as an 8-bit RGB PNG in memory. The bytes depend only on the pixels.
    ///
    /// # Errors
    /// [`Error::Png`] when the picture is empty or encoding fails.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        self.encode(&mut out, Path::new(""))?;
        Ok(out)
    }

    fn encode<W: Write>(&self, w: W, path: &Path) -> Result<()> {
        let err = |message: String| Error::Png {
            path: path.to_path_buf(),
            message,
        };
        if self.width == 0 || self.height == 0 {
            return Err(err(format!(
                "cannot encode an empty {}×{} picture",
                self.width, self.height
            )));
        }
        if self.rgb.len() != 3 * self.width as usize * self.height as usize {
            return Err(err(format!(
                "{} bytes for a {}×{} RGB picture (expected {})",
                self.rgb.len(),
                self.width,
                self.height,
                3 * self.width as usize * self.height as usize
            )));
        }
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
        writer
            .write_image_data(&self.rgb)
            .map_err(|e| err(e.to_string()))?;
        writer.finish().map_err(|e| err(e.to_string()))
    }

    /// Write as an 8-bit RGB PNG file (replacing an existing file).
    ///
    /// # Errors
    /// [`Error::Io`] when the file cannot be created, [`Error::Png`] when encoding fails.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let file = std::fs::File::create(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut w = BufWriter::new(file);
        self.encode(&mut w, path)?;
        w.flush().map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Read an 8-bit RGB or RGBA PNG file (alpha is dropped; grey is expanded).
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Png`] naming the file.
    pub fn read_png(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Image::from_png(&bytes).map_err(|e| match e {
            Error::Png { message, .. } => Error::Png {
                path: path.to_path_buf(),
                message,
            },
            other => other,
        })
    }

    /// Decode PNG bytes (8-bit grey, grey+alpha, RGB or RGBA; palettes are expanded).
    ///
    /// # Errors
    /// [`Error::Png`] when the data is not a PNG this reader supports.
    pub fn from_png(bytes: &[u8]) -> Result<Image> {
        let err = |message: String| Error::Png {
            path: Default::default(),
            message,
        };
        let mut dec = png::Decoder::new(bytes);
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = dec.read_info().map_err(|e| err(e.to_string()))?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| err(e.to_string()))?;
        let (w, h) = (info.width, info.height);
        let channels = match info.color_type {
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Indexed => return Err(err("unexpanded palette image".into())),
        };
        let mut rgb = Vec::with_capacity(3 * w as usize * h as usize);
        for px in buf[..info.buffer_size()].chunks_exact(channels) {
            match channels {
                1 | 2 => rgb.extend_from_slice(&[px[0]; 3]),
                _ => rgb.extend_from_slice(&px[..3]),
            }
        }
        Ok(Image {
            width: w,
            height: h,
            rgb,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacking_places_pictures() {
        let a = Image::new(2, 3, [255, 0, 0]);
        let b = Image::new(4, 1, [0, 255, 0]);
        let h = Image::hstack(&[a.clone(), b.clone()], [9, 9, 9]);
        assert_eq!((h.width, h.height), (6, 3));
        assert_eq!(h.pixel(1, 0), [255, 0, 0]);
        assert_eq!(h.pixel(3, 1), [0, 255, 0]);
        assert_eq!(h.pixel(3, 0), [9, 9, 9]);
        let v = Image::vstack(&[a, b], [9, 9, 9]);
        assert_eq!((v.width, v.height), (4, 4));
        assert_eq!(v.pixel(1, 0), [255, 0, 0]);
        assert_eq!(v.pixel(0, 0), [9, 9, 9]);
        assert_eq!(v.pixel(3, 3), [0, 255, 0]);
        assert_eq!(Image::hstack(&[], [0, 0, 0]).rgb.len(), 0);
    }

    #[test]
    fn png_round_trip() {
        let mut im = Image::new(5, 4, [10, 20, 30]);
        im.set_pixel(4, 3, [200, 100, 0]);
        im.blend_pixel(0, 0, [255, 255, 255], 0.5);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        im.save_png(&p).unwrap();
        let back = Image::read_png(&p).unwrap();
        assert_eq!(back, im);
        assert_eq!(im.to_png().unwrap(), std::fs::read(&p).unwrap());
        let e = Image::read_png(dir.path().join("missing.png")).unwrap_err();
        assert!(e.to_string().contains("missing.png"), "{e}");
        std::fs::write(&p, b"not a png").unwrap();
        let e = Image::read_png(&p).unwrap_err();
        assert!(
            e.to_string().contains("x.png") && e.to_string().contains("PNG"),
            "{e}"
        );
        assert!(Image::new(0, 3, [0; 3]).to_png().is_err());
    }

    #[test]
    fn blending_is_in_linear_light() {
        let mut im = Image::new(1, 1, [0, 0, 0]);
        im.blend_pixel(0, 0, [255, 255, 255], 0.5);
        // Half of white in linear light is sRGB ≈ 188, not 128.
        assert!(
            (im.pixel(0, 0)[0] as i32 - 188).abs() <= 1,
            "{:?}",
            im.pixel(0, 0)
        );
        im.blend_pixel(0, 0, [1, 2, 3], 1.0);
        assert_eq!(im.pixel(0, 0), [1, 2, 3]);
    }
}
