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
            let old = f32::from(self.pixels[i + c]);
            self.pixels[i + c] = (old + (f32::from(value) - old) * alpha).round() as u8;
        }
    }

    /// Darkens or tints a rectangle.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, rgb: [u8; 3], alpha: f32) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.blend(xx, yy, rgb, alpha);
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
