//! A fixed 256-colour palette: the scene's flat colours exactly, shading ramps for the Husky's
//! yellow and the greys, and a colour cube for the rest, with a lookup table so indexing a frame
//! is one table read per pixel.

use crate::render::geometry::palette;

/// Colours that must come out exactly as drawn.
pub const EXACT: [[u8; 3]; 12] = [
    palette::SKY,
    palette::GROUND,
    palette::PATH,
    palette::GOAL,
    palette::START,
    [230, 25, 75],
    [31, 95, 214],
    [255, 255, 255],
    [0, 0, 0],
    [240, 240, 240],
    [242, 200, 30],
    [20, 20, 24],
];

/// The palette index kept for "unchanged since the previous frame".
pub const TRANSPARENT: u8 = 255;

/// The palette and its 6-bit-per-channel lookup table, filled in as the frames need it
/// (a clip uses a few thousand of its 262,144 bins); a bin not yet looked up holds
/// [`TRANSPARENT`], which is never a bin's nearest colour.
pub struct Palette {
    colours: Vec<[u8; 3]>,
    lookup: Vec<u8>,
}

impl Default for Palette {
    fn default() -> Self {
        Self::new()
    }
}

/// The article's two run colours, whose shades the default palette carries.
const ARTICLE_RUNS: [[u8; 3]; 2] = [[230, 25, 75], [31, 95, 214]];
/// Shades kept of each shaded colour.
const SHADES: u16 = 8;
/// Runs whose colour gets shades (the chase panels' robots wear theirs); the rest are exact.
const SHADED_RUNS: usize = 4;

impl Palette {
    /// The palette for the article's two runs.
    pub fn new() -> Self {
        Self::for_runs(&ARTICLE_RUNS)
    }

    /// A palette with every run colour exact (up to 16), shades of the first four and of
    /// the Husky's yellow and the mud, greys, and a colour cube for the rest.
    pub fn for_runs(run_colours: &[[u8; 3]]) -> Self {
        let mut exact: Vec<[u8; 3]> = EXACT.to_vec();
        for colour in run_colours.iter().take(16) {
            if !exact.contains(colour) {
                exact.push(*colour);
            }
        }
        let mut colours = exact.clone();
        let shaded = [[242u8, 200, 30], palette::MUD]
            .into_iter()
            .chain(run_colours.iter().take(SHADED_RUNS).copied());
        for base in shaded {
            for i in 1..=SHADES {
                colours.push(base.map(|c| (u16::from(c) * i / SHADES) as u8));
            }
        }
        // Greys for the walls, chassis, tyres and ground grid.
        for i in 0..32u16 {
            let v = (i * 255 / 31) as u8;
            colours.push([v, v, v]);
        }
        // A 5 × 5 × 5 colour cube for everything else.
        for r in 0..5u16 {
            for g in 0..5u16 {
                for b in 0..5u16 {
                    colours.push([
                        (r * 255 / 4) as u8,
                        (g * 255 / 4) as u8,
                        (b * 255 / 4) as u8,
                    ]);
                }
            }
        }
        colours.truncate(usize::from(TRANSPARENT));
        colours.resize(usize::from(TRANSPARENT), [0, 0, 0]);
        // The transparent slot: never the nearest colour of anything.
        colours.push([255, 0, 255]);
        let mut lookup = vec![TRANSPARENT; 1 << 18];
        // A bin holding an exact colour maps to that colour.
        for (index, colour) in exact.iter().enumerate() {
            lookup[bin_of(*colour)] = index as u8;
        }
        Palette { colours, lookup }
    }

    /// The palette index of a pixel: its bin's nearest colour (by the bin's centre).
    #[inline]
    fn index_of(&mut self, p: &[u8]) -> u8 {
        let bin = bin_of([p[0], p[1], p[2]]);
        match self.lookup[bin] {
            TRANSPARENT => self.look_up(bin),
            known => known,
        }
    }

    #[cold]
    fn look_up(&mut self, bin: usize) -> u8 {
        let centre = [(bin >> 12) & 63, (bin >> 6) & 63, bin & 63].map(|c| (c * 4 + 2) as i32);
        let index = nearest(&self.colours[..usize::from(TRANSPARENT)], centre) as u8;
        self.lookup[bin] = index;
        index
    }

    /// The palette as the GIF's global colour table.
    pub fn rgb(&self) -> &[u8] {
        bytemuck::cast_slice(&self.colours)
    }

    /// The colour of palette entry `index`.
    pub fn colour(&self, index: u8) -> [u8; 3] {
        self.colours[usize::from(index)]
    }

    /// RGBA pixels → palette indices.
    pub fn index_frame(&mut self, rgba: &[u8]) -> Vec<u8> {
        rgba.chunks_exact(4).map(|p| self.index_of(p)).collect()
    }

    /// RGBA pixels → palette indices, with [`TRANSPARENT`] where a pixel's index is the
    /// one in `previous`; `previous` becomes this frame's indices. No pixel's index is
    /// [`TRANSPARENT`], so a `previous` of all [`TRANSPARENT`] gives every pixel's index.
    pub fn index_changes(&mut self, rgba: &[u8], previous: &mut [u8]) -> Vec<u8> {
        rgba.chunks_exact(4)
            .zip(previous)
            .map(|(p, before)| {
                let now = self.index_of(p);
                if now == *before {
                    TRANSPARENT
                } else {
                    *before = now;
                    now
                }
            })
            .collect()
    }
}

fn bin_of([r, g, b]: [u8; 3]) -> usize {
    (usize::from(r >> 2) << 12) | (usize::from(g >> 2) << 6) | usize::from(b >> 2)
}

fn nearest(colours: &[[u8; 3]], target: [i32; 3]) -> usize {
    let mut best = (i32::MAX, 0);
    for (i, c) in colours.iter().enumerate() {
        let d: i32 = (0..3)
            .map(|k| {
                let e = i32::from(c[k]) - target[k];
                e * e
            })
            .sum();
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_colours_stay_exact() {
        let mut palette = Palette::new();
        assert_eq!(palette.rgb().len(), 256 * 3);
        for colour in EXACT {
            let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
            assert_eq!(palette.colour(index), colour);
        }
    }

    #[test]
    fn every_run_colour_is_exact() {
        let runs = crate::scenario::RUN_PALETTE;
        let mut palette = Palette::for_runs(&runs);
        for colour in runs.iter().chain(&EXACT) {
            let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
            assert_eq!(palette.colour(index), *colour);
        }
    }

    #[test]
    fn unchanged_pixels_become_transparent() {
        let mut palette = Palette::new();
        let first = [palette::SKY, palette::GROUND, [100, 50, 200]]
            .map(|[r, g, b]| [r, g, b, 255])
            .concat();
        let mut previous = vec![TRANSPARENT; 3];
        // Against no previous frame, every pixel is its own index.
        assert_eq!(
            palette.index_changes(&first, &mut previous),
            palette.index_frame(&first)
        );
        let second = [palette::SKY, palette::PATH, [100, 50, 200]]
            .map(|[r, g, b]| [r, g, b, 255])
            .concat();
        let changes = palette.index_changes(&second, &mut previous);
        assert_eq!(changes[0], TRANSPARENT);
        assert_eq!(palette.colour(changes[1]), palette::PATH);
        assert_eq!(changes[2], TRANSPARENT);
        assert_eq!(previous, palette.index_frame(&second));
    }

    #[test]
    fn nothing_maps_to_the_transparent_slot() {
        let mut palette = Palette::new();
        let all: Vec<u8> = (0..=255u8).flat_map(|v| [v, 255 - v, v / 2, 255]).collect();
        assert!(palette.index_frame(&all).iter().all(|&i| i != TRANSPARENT));
    }

    #[test]
    fn other_colours_land_close() {
        let mut palette = Palette::new();
        for colour in [[100u8, 50, 200], [12, 240, 90], [128, 128, 128]] {
            let index = palette.index_frame(&[colour[0], colour[1], colour[2], 255])[0];
            let got = palette.colour(index);
            let error: i32 = (0..3)
                .map(|k| (i32::from(got[k]) - i32::from(colour[k])).abs())
                .max()
                .unwrap();
            assert!(error <= 40, "{colour:?} → {got:?}");
        }
    }
}
