//! FXAA on the CPU (after Timothy Lottes' FXAA 3.11, console variant), applied to the read-back
//! frame. On a CPU adapter a full-screen shader pass costs as much as 4× multisampling; done here,
//! only edge pixels do real work, and it runs on a worker while the adapter draws the next frame.

/// A pixel is left alone when its neighbourhood's luma range is below max(MIN, highest / 8)
/// (FXAA's 0.0312 absolute and 0.125 relative thresholds, on 0–255 lumas).
const EDGE_THRESHOLD_MIN: u8 = 8;
/// The longest blend, in pixels.
const SPAN_MAX: f32 = 8.0;

/// Luma of an sRGB pixel, 0–255 (Rec. 601 weights in fixed point).
#[cfg(test)]
fn luma(p: &[u8]) -> u8 {
    ((u32::from(p[0]) * 77 + u32::from(p[1]) * 150 + u32::from(p[2]) * 29) >> 8) as u8
}

/// [`luma`] of a pixel read as one little-endian word (red in the low byte), which the
/// compiler turns into wide shifts and masks rather than byte-by-byte loads.
fn luma_of_word(p: u32) -> u8 {
    let (r, g, b) = (p & 0xff, (p >> 8) & 0xff, (p >> 16) & 0xff);
    ((r * 77 + g * 150 + b * 29) >> 8) as u8
}

/// Smooths the edges of an RGBA8 image (sRGB bytes, worked on as they are: FXAA wants gamma
/// space). Alpha is left as it is.
///
/// Every blend reads the image as it came in: the lumas are worked out first, then each core
/// finds its rows' edge pixels and their new colours, and those are written back at the end
/// (a few percent of the pixels), so the image is never copied whole.
pub fn fxaa(rgba: &mut [u8], width: u32, height: u32) {
    let (w, h) = (width as usize, height as usize);
    if w < 3 || h < 3 {
        return;
    }
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(4);
    let mut lumas = vec![0u8; w * h];
    let rows_each = h.div_ceil(threads);
    std::thread::scope(|scope| {
        let pixels = rgba.chunks(rows_each * w * 4);
        for (share, source) in lumas.chunks_mut(rows_each * w).zip(pixels) {
            scope.spawn(move || {
                for (l, p) in share.iter_mut().zip(source.chunks_exact(4)) {
                    *l = luma_of_word(u32::from_le_bytes([p[0], p[1], p[2], p[3]]));
                }
            });
        }
    });
    // Strips of rows dealt to the cores in turn (edges cluster where the robots are, so
    // interleaved strips share the work evenly).
    const STRIP_ROWS: usize = 8;
    let strips = h.div_ceil(STRIP_ROWS);
    let source: &[u8] = rgba;
    let changes: Vec<Vec<(usize, [u8; 3])>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|first| {
                let lumas = &lumas;
                scope.spawn(move || {
                    let mut changes = Vec::new();
                    let mut edge = Vec::with_capacity(w);
                    for strip in (first..strips).step_by(threads) {
                        let rows = strip * STRIP_ROWS..((strip + 1) * STRIP_ROWS).min(h);
                        for y in rows.filter(|&y| y > 0 && y + 1 < h) {
                            smooth_row(source, lumas, (w, h), y, &mut edge, &mut changes);
                        }
                    }
                    changes
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|worker| {
                worker
                    .join()
                    .unwrap_or_else(|e| std::panic::resume_unwind(e))
            })
            .collect()
    });
    for (index, rgb) in changes.into_iter().flatten() {
        rgba[index..index + 3].copy_from_slice(&rgb);
    }
}

/// FXAA for the pixels of row `y` (not the first or last column): each edge pixel's byte
/// offset and new colour, pushed onto `changes`. `edge` is scratch space.
fn smooth_row(
    source: &[u8],
    lumas: &[u8],
    (w, h): (usize, usize),
    y: usize,
    edge: &mut Vec<bool>,
    changes: &mut Vec<(usize, [u8; 3])>,
) {
    let above = &lumas[(y - 1) * w..y * w];
    let row = &lumas[y * w..(y + 1) * w];
    let below = &lumas[(y + 1) * w..(y + 2) * w];
    // The edge test for the whole row first, written so the compiler can vectorise it.
    edge.clear();
    edge.extend(
        (above[..w - 2].iter().zip(&above[2..]))
            .zip(below[..w - 2].iter().zip(&below[2..]))
            .zip(&row[1..w - 1])
            .map(|(((&nw, &ne), (&sw, &se)), &m)| {
                let low = m.min(nw).min(ne).min(sw).min(se);
                let high = m.max(nw).max(ne).max(sw).max(se);
                high - low >= EDGE_THRESHOLD_MIN.max(high >> 3)
            }),
    );
    for x in (1..w - 1).filter(|&x| edge[x - 1]) {
        let (m, nw, ne, sw, se) = (
            row[x],
            above[x - 1],
            above[x + 1],
            below[x - 1],
            below[x + 1],
        );
        let low = m.min(nw).min(ne).min(sw).min(se);
        let high = m.max(nw).max(ne).max(sw).max(se);
        let diagonal = [nw, ne, sw, se].map(|l| f32::from(l) / 255.0);
        let chosen = blend(source, (w, h), (x, y), diagonal, (low, high));
        changes.push(((y * w + x) * 4, chosen));
    }
}

/// The directional blend for one edge pixel, from its diagonal lumas (0–1) and the
/// neighbourhood's luma range (0–255).
fn blend(
    source: &[u8],
    (w, h): (usize, usize),
    (x, y): (usize, usize),
    diagonal: [f32; 4],
    (low, high): (u8, u8),
) -> [u8; 3] {
    let [nw, ne, sw, se] = diagonal;
    let mut dx = -((nw + ne) - (sw + se));
    let mut dy = (nw + sw) - (ne + se);
    let reduce = ((nw + ne + sw + se) * (0.25 / 8.0)).max(1.0 / 128.0);
    let scale = 1.0 / (dx.abs().min(dy.abs()) + reduce);
    dx = (dx * scale).clamp(-SPAN_MAX, SPAN_MAX);
    dy = (dy * scale).clamp(-SPAN_MAX, SPAN_MAX);
    let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
    let sample = |t: f32| bilinear(source, w, h, cx + dx * t, cy + dy * t);
    let near = mix(sample(1.0 / 3.0 - 0.5), sample(2.0 / 3.0 - 0.5), 0.5);
    let outer = mix(sample(-0.5), sample(0.5), 0.5);
    let far = mix(near, outer, 0.5);
    let far_luma = 0.299 * far[0] + 0.587 * far[1] + 0.114 * far[2];
    let chosen = if far_luma < f32::from(low) || far_luma > f32::from(high) {
        near
    } else {
        far
    };
    [chosen[0], chosen[1], chosen[2]].map(round_byte)
}

/// `c.round().clamp(0.0, 255.0) as u8`, without the library call: for a number in [0, 255],
/// the whole part by truncation and the fraction (exact in floating point) against one half.
fn round_byte(c: f32) -> u8 {
    let c = c.clamp(0.0, 255.0);
    let whole = c as u8;
    if c - f32::from(whole) >= 0.5 {
        whole + 1
    } else {
        whole
    }
}

/// A colour as four lanes (red, green, blue and the alpha, which goes along unused), so that
/// each step works on all of them at once.
type Lanes = [f32; 4];

fn mix(a: Lanes, b: Lanes, t: f32) -> Lanes {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
        a[3] + (b[3] - a[3]) * t,
    ]
}

/// The colour at (x, y) in pixel units (pixel centres at +0.5), clamped to the image.
#[inline(always)]
fn bilinear(rgba: &[u8], w: usize, h: usize, x: f32, y: f32) -> Lanes {
    let x = (x - 0.5).clamp(0.0, (w - 1) as f32);
    let y = (y - 0.5).clamp(0.0, (h - 1) as f32);
    // Both are clamped to be non-negative: truncation is the floor.
    let (x0, y0) = (x as usize, y as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let texel = |x: usize, y: usize| -> Lanes {
        let i = (y * w + x) * 4;
        let p: [u8; 4] = rgba[i..i + 4].try_into().expect("four bytes a pixel");
        p.map(f32::from)
    };
    mix(
        mix(texel(x0, y0), texel(x1, y0), fx),
        mix(texel(x0, y1), texel(x1, y1), fx),
        fy,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: usize, h: usize, f: impl Fn(usize, usize) -> u8) -> Vec<u8> {
        let mut v = Vec::with_capacity(w * h * 4);
        for y in 0..h {
            for x in 0..w {
                let c = f(x, y);
                v.extend_from_slice(&[c, c, c, 255]);
            }
        }
        v
    }

    #[test]
    fn rounding_matches_the_library() {
        let mut c = -3.0_f32;
        while c < 260.0 {
            assert_eq!(round_byte(c), c.round().clamp(0.0, 255.0) as u8, "{c}");
            c += 0.0625;
        }
        for c in [
            0.49999997,
            0.5,
            1.5,
            254.49998,
            254.5,
            255.0,
            f32::NAN,
            f32::INFINITY,
        ] {
            assert_eq!(round_byte(c), c.round().clamp(0.0, 255.0) as u8, "{c}");
        }
    }

    #[test]
    fn the_word_luma_is_the_byte_luma() {
        for (r, g, b) in [
            (0, 0, 0),
            (255, 255, 255),
            (255, 0, 0),
            (0, 255, 0),
            (0, 0, 255),
        ]
        .into_iter()
        .chain((0..=255u8).map(|v| (v, 255 - v, v / 3)))
        {
            let p = [r, g, b, 77];
            assert_eq!(luma_of_word(u32::from_le_bytes(p)), luma(&p), "{p:?}");
        }
    }

    #[test]
    fn flat_areas_are_untouched() {
        let mut flat = image(16, 16, |_, _| 128);
        let before = flat.clone();
        fxaa(&mut flat, 16, 16);
        assert_eq!(flat, before);
    }

    #[test]
    fn a_jagged_edge_gets_intermediate_shades() {
        // A staircase: dark below the line y = x / 3.
        let mut stairs = image(32, 32, |x, y| if y * 3 > x { 20 } else { 230 });
        let before = stairs.clone();
        fxaa(&mut stairs, 32, 32);
        assert_ne!(stairs, before);
        let intermediate = stairs.chunks(4).filter(|p| p[0] > 40 && p[0] < 210).count();
        assert!(intermediate > 10, "{intermediate} blended pixels");
        assert!(stairs.chunks(4).all(|p| p[3] == 255));
    }
}
