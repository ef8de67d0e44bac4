//! Panel labels, drawn on the read-back frame with a font compiled into the binary.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

/// DejaVu Sans (see assets/fonts/LICENSE-DejaVu.txt).
pub const FONT_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font name plots (figures and the plot panel) draw with: the embedded font, registered
/// with plotters by [`register_plot_font`].
pub const PLOT_FONT: &str = "sans-serif";

/// Registers the embedded font with plotters under [`PLOT_FONT`] (once).
pub fn register_plot_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ =
            plotters::style::register_font(PLOT_FONT, plotters::style::FontStyle::Normal, FONT_TTF);
    });
}

/// The embedded font.
pub fn font() -> FontRef<'static> {
    FontRef::try_from_slice(FONT_TTF).expect("the embedded font is a valid TrueType file")
}

/// `old` moved towards `value` by `alpha`, rounded.
fn blended(old: u8, value: u8, alpha: f32) -> u8 {
    let old = f32::from(old);
    (old + (f32::from(value) - old) * alpha).round() as u8
}

/// An RGBA8 image to draw on.
pub struct Canvas<'a> {
    pub pixels: &'a mut [u8],
    pub width: u32,
    pub height: u32,
}

impl Canvas<'_> {
    fn blend(&mut self, x: i64, y: i64, rgb: [u8; 3], alpha: f32) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        for (c, &value) in rgb.iter().enumerate() {
            self.pixels[i + c] = blended(self.pixels[i + c], value, alpha);
        }
    }

    /// Darkens or tints a rectangle. Its colour and opacity are the same at every pixel, so
    /// each channel's 256 possible results are worked out once and looked up.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, rgb: [u8; 3], alpha: f32) {
        let tables = rgb
            .map(|value| std::array::from_fn::<u8, 256, _>(|old| blended(old as u8, value, alpha)));
        let (width, height) = (i64::from(self.width), i64::from(self.height));
        let x0 = x.clamp(0, width);
        let x1 = (x + w).clamp(x0, width);
        for yy in y.max(0)..(y + h).min(height) {
            let row = yy as usize * self.width as usize;
            let pixels = &mut self.pixels[(row + x0 as usize) * 4..(row + x1 as usize) * 4];
            for pixel in pixels.chunks_exact_mut(4) {
                for (channel, table) in pixel.iter_mut().zip(&tables) {
                    *channel = table[usize::from(*channel)];
                }
            }
        }
    }

    /// Width in pixels of `text` at `size_px`.
    pub fn text_width(font: &FontRef<'_>, text: &str, size_px: f32) -> f32 {
        let scaled = font.as_scaled(PxScale::from(size_px));
        let mut width = 0.0;
        let mut previous = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                width += scaled.kern(p, id);
            }
            width += scaled.h_advance(id);
            previous = Some(id);
        }
        width
    }

    /// Draws `text` with its top-left corner at (x, y).
    pub fn text(
        &mut self,
        font: &FontRef<'_>,
        text: &str,
        x: f32,
        y: f32,
        size_px: f32,
        rgb: [u8; 3],
    ) {
        let scaled = font.as_scaled(PxScale::from(size_px));
        let mut caret = x;
        let baseline = y + scaled.ascent();
        let mut previous = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                caret += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(PxScale::from(size_px), point(caret, baseline));
            caret += scaled.h_advance(id);
            previous = Some(id);
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    self.blend(
                        bounds.min.x as i64 + i64::from(gx),
                        bounds.min.y as i64 + i64::from(gy),
                        rgb,
                        coverage.min(1.0),
                    );
                });
            }
        }
    }

    /// Lines of text on a translucent dark box at the top-left of a panel.
    /// The size (width, height) in pixels of the box [`Canvas::label`] draws for `lines`.
    pub fn label_size(font: &FontRef<'_>, lines: &[(String, [u8; 3])], size_px: f32) -> (f32, f32) {
        let pad = (size_px * 0.35).round();
        let line_h = (size_px * 1.2).round();
        let width = lines
            .iter()
            .map(|(t, _)| Self::text_width(font, t, size_px))
            .fold(0.0, f32::max);
        (
            (width + 2.0 * pad).ceil(),
            (lines.len() as f32 * line_h + 2.0 * pad - (line_h - size_px)).ceil(),
        )
    }

    pub fn label(
        &mut self,
        font: &FontRef<'_>,
        lines: &[(String, [u8; 3])],
        x: f32,
        y: f32,
        size_px: f32,
    ) {
        let pad = (size_px * 0.35).round();
        let line_h = (size_px * 1.2).round();
        let (w, h) = Self::label_size(font, lines, size_px);
        self.fill_rect(x as i64, y as i64, w as i64, h as i64, [20, 20, 24], 0.6);
        for (i, (text, rgb)) in lines.iter().enumerate() {
            self.text(
                font,
                text,
                x + pad,
                y + pad + i as f32 * line_h,
                size_px,
                *rgb,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filled_rectangle_is_each_pixel_blended() {
        let (w, h) = (23u32, 11u32);
        let pixels: Vec<u8> = (0..w * h * 4).map(|i| (i * 37 % 256) as u8).collect();
        let mut filled = pixels.clone();
        let mut canvas = Canvas {
            pixels: &mut filled,
            width: w,
            height: h,
        };
        // Partly off the canvas on the left and at the bottom.
        canvas.fill_rect(-3, 4, 12, 20, [20, 20, 24], 0.6);
        let mut one_by_one = pixels.clone();
        let mut canvas = Canvas {
            pixels: &mut one_by_one,
            width: w,
            height: h,
        };
        for y in 4..24 {
            for x in -3..9 {
                canvas.blend(x, y, [20, 20, 24], 0.6);
            }
        }
        assert_eq!(filled, one_by_one);
        assert_ne!(filled, pixels);
        // Alpha and the pixels outside the rectangle are untouched.
        assert_eq!(filled[3], pixels[3]);
        assert_eq!(
            filled[(4 * w as usize + 10) * 4],
            pixels[(4 * w as usize + 10) * 4]
        );
    }

    #[test]
    fn text_marks_pixels() {
        let font = font();
        let mut pixels = vec![0u8; 100 * 30 * 4];
        let mut canvas = Canvas {
            pixels: &mut pixels,
            width: 100,
            height: 30,
        };
        canvas.text(&font, "open", 2.0, 2.0, 16.0, [255, 255, 255]);
        assert!(pixels.chunks(4).filter(|p| p[0] > 128).count() > 30);
        assert!(
            Canvas::text_width(&font, "open loop", 16.0) > Canvas::text_width(&font, "open", 16.0)
        );
    }
}
