//! Bitmap floorplans: Stage's pixel rule and the merge of wall pixels into rectangles.
//!
//! Stage (2.x through gdk-pixbuf, 3-4 through FLTK) tests the *first sample* of each decoded
//! pixel: `pixel[0] > 127` is free, so a pixel whose first sample is 127 or less is a wall.
//! The first sample is the grey level of a grey image and the red channel of an RGB, RGBA or
//! palette image (Stage computes no luminance; alpha is ignored). PNG is decoded the same
//! way here: palettes and low bit depths expanded to 8 bits, 16-bit samples cut to their
//! high byte.

use std::io::Cursor;

/// A pixel whose first sample is at or below this is a wall (Stage's threshold).
pub const WALL_THRESHOLD: u8 = 127;
/// The largest bitmap read, pixels (4096 x 4096); a larger one is refused before decoding.
pub const MAX_BITMAP_PIXELS: u64 = 1 << 24;
/// The largest PNG file read, bytes.
pub const MAX_BITMAP_BYTES: u64 = 64 * 1024 * 1024;

/// Which pixels are walls. Row 0 is the top of the image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bitmap {
    /// Columns, pixels.
    pub width: usize,
    /// Rows, pixels.
    pub height: usize,
    wall: Vec<bool>,
}

/// A rectangle of wall pixels: columns `x0..x1`, rows `y0..y1` (row 0 at the top).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// The first column.
    pub x0: usize,
    /// The first row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
}

impl Bitmap {
    /// Decodes a PNG; the error says why it cannot be used.
    pub fn from_png(bytes: &[u8]) -> Result<Bitmap, String> {
        Bitmap::from_png_within(bytes, MAX_BITMAP_PIXELS)
    }

    /// [`Bitmap::from_png`] for an image of at most `max_pixels` (what is left of
    /// [`MAX_BITMAP_PIXELS`] after the other bitmaps of a world), checked from the header.
    pub fn from_png_within(bytes: &[u8], max_pixels: u64) -> Result<Bitmap, String> {
        if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            return Err("not a PNG image (idiorust reads PNG bitmaps; convert other formats to PNG)".into());
        }
        let limits = png::Limits { bytes: (MAX_BITMAP_PIXELS as usize).saturating_mul(8) };
        let mut decoder = png::Decoder::new_with_limits(Cursor::new(bytes), limits);
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder.read_info().map_err(|e| format!("cannot decode the PNG: {e}"))?;
        let (w, h) = reader.info().size();
        let pixels = u64::from(w) * u64::from(h);
        if pixels > MAX_BITMAP_PIXELS {
            return Err(format!(
                "{w} x {h} pixels is more than the {MAX_BITMAP_PIXELS} pixels (4096 x 4096) a bitmap may have; \
                 scale the image down"
            ));
        }
        if pixels > max_pixels {
            return Err(format!(
                "{w} x {h} pixels is more than the {max_pixels} pixels left of the {MAX_BITMAP_PIXELS} the bitmaps \
                 of one world may have together"
            ));
        }
        if pixels == 0 {
            return Err("the image has no pixels".into());
        }
        let size = reader.output_buffer_size().ok_or("the image is too large to decode")?;
        let mut buf = vec![0u8; size];
        let out = reader.next_frame(&mut buf).map_err(|e| format!("cannot decode the PNG: {e}"))?;
        let samples = out.color_type.samples();
        let (width, height) = (out.width as usize, out.height as usize);
        let mut wall = Vec::with_capacity(width * height);
        for y in 0..height {
            let row = buf.get(y * out.line_size..).unwrap_or_default();
            for x in 0..width {
                let first = row.get(x * samples).copied().unwrap_or(u8::MAX);
                wall.push(first <= WALL_THRESHOLD);
            }
        }
        Ok(Bitmap { width, height, wall })
    }

    /// A bitmap from rows of booleans (tests), `true` for a wall.
    pub fn from_rows(rows: &[&[bool]]) -> Bitmap {
        let width = rows.first().map_or(0, |r| r.len());
        let wall = rows.iter().flat_map(|r| (0..width).map(|x| r.get(x).copied().unwrap_or(false))).collect();
        Bitmap { width, height: rows.len(), wall }
    }

    /// Whether pixel (`x`, `y`) is a wall (false outside the image).
    pub fn is_wall(&self, x: usize, y: usize) -> bool {
        x < self.width && self.wall.get(y * self.width + x).copied().unwrap_or(false)
    }

    /// The wall pixels.
    pub fn wall_count(&self) -> usize {
        self.wall.iter().filter(|&&w| w).count()
    }

    /// The wall pixels as rectangles with exact pixel edges, covering every wall pixel once:
    /// each row's runs, a run merged with the same run of the rows below. Sorted by top row,
    /// then left column.
    pub fn rects(&self) -> Vec<PixelRect> {
        use std::collections::BTreeMap;
        let mut open: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut done = Vec::new();
        for y in 0..=self.height {
            let mut runs = Vec::new();
            if y < self.height {
                let mut x = 0;
                while x < self.width {
                    if self.is_wall(x, y) {
                        let start = x;
                        while x < self.width && self.is_wall(x, y) {
                            x += 1;
                        }
                        runs.push((start, x));
                    } else {
                        x += 1;
                    }
                }
            }
            let mut next = BTreeMap::new();
            for run in runs {
                let top = open.remove(&run).unwrap_or(y);
                next.insert(run, top);
            }
            for ((x0, x1), y0) in std::mem::take(&mut open) {
                done.push(PixelRect { x0, y0, x1, y1: y });
            }
            open = next;
        }
        done.sort_by_key(|r| (r.y0, r.x0));
        done
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn runs_merge_into_rectangles_covering_each_pixel_once() {
        let (o, x) = (false, true);
        let b = Bitmap::from_rows(&[&[x, x, o, x], &[x, x, o, x], &[o, x, x, x], &[o, o, o, o]]);
        let rects = b.rects();
        let mut covered = [0; 16];
        for r in &rects {
            for yy in r.y0..r.y1 {
                for xx in r.x0..r.x1 {
                    covered[yy * 4 + xx] += 1;
                }
            }
        }
        for yy in 0..4 {
            for xx in 0..4 {
                assert_eq!(covered[yy * 4 + xx], usize::from(b.is_wall(xx, yy)), "({xx}, {yy})");
            }
        }
        assert_eq!(rects[0], PixelRect { x0: 0, y0: 0, x1: 2, y1: 2 });
        assert_eq!(rects.len(), 3);
    }

    #[test]
    fn non_png_and_corrupt_png_are_refused() {
        assert!(Bitmap::from_png(b"GIF89a").unwrap_err().contains("not a PNG"));
        let e = Bitmap::from_png(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR").unwrap_err();
        assert!(e.contains("cannot decode"), "{e}");
    }
}
