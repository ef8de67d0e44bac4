//! Writes pathreel's own ROS map of a warehouse (`assets/maps/warehouse.pgm` and `.yaml`): a
//! 30 m × 40 m hall at 0.05 m a cell with racks and aisles, pillars, pallets left in two aisles
//! and an office with a door, surrounded by unknown space, in map_server's conventions (black
//! occupied, white free, grey 205 unknown; the origin is the lower-left pixel's pose).
//!
//! Run with `cargo run --example make_warehouse`; the output is committed, so this is only needed
//! after changing the layout.

use std::path::Path;

/// Metres a pixel.
const RESOLUTION_M: f64 = 0.05;
/// The map frame position of the lower-left pixel: the hall's corner is at (0, 0), with a metre
/// of unknown space around it.
const ORIGIN_M: [f64; 2] = [-1.0, -1.0];
/// Image size in pixels: the 30 × 40 m hall and the margin.
const WIDTH: usize = 640;
const HEIGHT: usize = 840;

const FREE: u8 = 254;
const OCCUPIED: u8 = 0;
const UNKNOWN: u8 = 205;

struct Image {
    pixels: Vec<u8>,
}

impl Image {
    /// Fills the rectangle from (x0, y0) to (x1, y1), map frame metres, with `value`.
    fn rect(&mut self, [x0, y0]: [f64; 2], [x1, y1]: [f64; 2], value: u8) {
        let col = |x: f64| ((x - ORIGIN_M[0]) / RESOLUTION_M).round() as usize;
        // Image rows count from the top; map y from the bottom.
        let row = |y: f64| HEIGHT - ((y - ORIGIN_M[1]) / RESOLUTION_M).round() as usize;
        for r in row(y1)..row(y0) {
            for c in col(x0)..col(x1) {
                self.pixels[r * WIDTH + c] = value;
            }
        }
    }
}

fn main() -> std::io::Result<()> {
    let mut image = Image {
        pixels: vec![UNKNOWN; WIDTH * HEIGHT],
    };
    // ── The hall: free floor inside 0.2 m walls ─────────────────
    image.rect([-0.2, -0.2], [30.2, 40.2], OCCUPIED);
    image.rect([0.0, 0.0], [30.0, 40.0], FREE);
    // ── Racks: 1 m deep, 2.5 m aisles, in two blocks with a cross aisle between ─
    for k in 0..7 {
        let x = 3.0 + 3.5 * f64::from(k);
        image.rect([x, 4.0], [x + 1.0, 17.0], OCCUPIED);
        image.rect([x, 22.0], [x + 1.0, 35.0], OCCUPIED);
    }
    // ── Pillars along the east side ─────────────────────────────
    for y in [8.0, 16.0, 24.0, 32.0] {
        image.rect([27.3, y], [27.7, y + 0.4], OCCUPIED);
    }
    // ── Pallets left in two aisles, and one in the cross aisle ──
    image.rect([4.6, 10.0], [5.8, 11.2], OCCUPIED);
    image.rect([15.2, 27.0], [16.4, 28.2], OCCUPIED);
    image.rect([12.0, 19.0], [13.2, 20.2], OCCUPIED);
    // ── The office in the north-east corner, its door facing west ─
    image.rect([25.0, 36.0], [30.0, 36.2], OCCUPIED);
    image.rect([25.0, 36.0], [25.2, 40.0], OCCUPIED);
    image.rect([24.9, 37.2], [25.3, 38.8], FREE);

    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/maps");
    std::fs::create_dir_all(&dir)?;
    let mut pgm = format!("P5\n{WIDTH} {HEIGHT}\n255\n").into_bytes();
    pgm.extend_from_slice(&image.pixels);
    std::fs::write(dir.join("warehouse.pgm"), pgm)?;
    let yaml = format!(
        "image: warehouse.pgm\nmode: trinary\nresolution: {RESOLUTION_M}\n\
         origin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.1\n",
        ORIGIN_M[0], ORIGIN_M[1]
    );
    std::fs::write(dir.join("warehouse.yaml"), yaml)?;
    println!("wrote {}", dir.join("warehouse.yaml").display());
    Ok(())
}
