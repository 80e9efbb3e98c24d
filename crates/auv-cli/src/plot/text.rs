//! Text on the bitmap backend, laid out with each glyph's bearings.
//!
//! plotters 0.3.7 rasterises `ab_glyph` text glyph by glyph at the pen position without the
//! glyph's left bearing and with per-glyph rounding, which shifts narrow glyphs (the decimal
//! point of `0.252` sits raised and apart). [`Crisp`] wraps a backend and draws text itself:
//! glyphs positioned at their exact pen position on one baseline, kerned, anti-aliased by
//! coverage, anchored and rotated as plotters' own `draw_text` does. Every other primitive
//! goes to the wrapped backend.

use plotters::prelude::DrawingBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle,
};
use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`).
pub const NORMAL: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// DejaVu Sans Bold.
pub const BOLD: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-Bold.ttf");

struct Fonts {
    normal: FontRef<'static>,
    bold: FontRef<'static>,
}

/// The embedded fonts, parsed once (`None` if they were not valid, which a test rules out).
fn fonts() -> Option<&'static Fonts> {
    static FONTS: OnceLock<Option<Fonts>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            Some(Fonts {
                normal: FontRef::try_from_slice(NORMAL).ok()?,
                bold: FontRef::try_from_slice(BOLD).ok()?,
            })
        })
        .as_ref()
}

/// The scale at which one em is `size / 1.24` px: the `font-size` plotters' SVG backend
/// writes for a font of `size`, so the PNG's text matches the SVG's.
fn em(font: &FontRef<'static>, size: f32) -> PxScale {
    let units = font.units_per_em().unwrap_or(2048.0);
    PxScale::from(size / 1.24 * font.height_unscaled() / units)
}

/// Width and height (ascent + descent) of `text` at `size` px per em, and its ascent.
fn layout(font: &FontRef<'static>, size: f32, text: &str) -> (f32, f32, f32) {
    let f = font.as_scaled(em(font, size));
    let mut caret = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            caret += f.kern(p, id);
        }
        caret += f.h_advance(id);
        prev = Some(id);
    }
    (caret, f.ascent() - f.descent(), f.ascent())
}

/// A backend whose text is drawn by [`layout`] (see the module documentation).
pub struct Crisp<B>(pub B);

impl<B: DrawingBackend> Crisp<B> {
    fn font(style: &impl BackendTextStyle) -> Option<&'static FontRef<'static>> {
        let f = fonts()?;
        Some(match style.style() {
            FontStyle::Bold => &f.bold,
            _ => &f.normal,
        })
    }
}

impl<B: DrawingBackend> DrawingBackend for Crisp<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        match Self::font(style) {
            Some(font) => {
                let (w, h, _) = layout(font, style.size() as f32, text);
                Ok((w.ceil() as u32, h.ceil() as u32))
            }
            None => self.0.estimate_text_size(text, style),
        }
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        let Some(font) = Self::font(style) else {
            return self.0.draw_text(text, style, pos);
        };
        if color.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size() as f32;
        let (width, height, ascent) = layout(font, size, text);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Right => -width,
            HPos::Center => -width / 2.0,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -height / 2.0,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let scale = em(font, size);
        let scaled = font.as_scaled(scale);
        let mut caret = 0.0;
        let mut prev = None;
        let mut pixels = Vec::new();
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                caret += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(scale, point(caret + dx, ascent + dy));
            caret += scaled.h_advance(id);
            prev = Some(id);
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|x, y, coverage| {
                    if coverage > 0.004 {
                        pixels.push((
                            b.min.x as i32 + x as i32,
                            b.min.y as i32 + y as i32,
                            coverage,
                        ));
                    }
                });
            }
        }
        for (x, y, coverage) in pixels {
            let (x, y) = trans.transform(x, y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let c = BackendColor {
                    alpha: color.alpha * f64::from(coverage.min(1.0)),
                    rgb: color.rgb,
                };
                self.0.draw_pixel((x, y), c)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_fonts_parse_and_lay_out_text() {
        let f = fonts().expect("the embedded DejaVu fonts are valid TrueType");
        // DejaVu Sans: ascent 0.928 em, descent 0.236 em; "0.252" is 5 advances. Size 24.8
        // is 20 px per em.
        let (w, h, a) = layout(&f.normal, 24.8, "0.252");
        assert!((a - 0.928 * 20.0).abs() < 0.3, "ascent {a}");
        assert!((h - 1.164 * 20.0).abs() < 0.5, "height {h}");
        // Digits advance 1303/2048 em, the point 651/2048 em.
        let em = 20.0 / 2048.0;
        assert!((w - (4.0 * 1303.0 + 651.0) * em).abs() < 0.5, "width {w}");
        let (wb, _, _) = layout(&f.bold, 24.8, "0.252");
        assert!(wb > w, "bold is wider: {wb} vs {w}");
    }
}
