//! Map files: a ROS map_server YAML with its PGM or PNG, a MovingAI `.map`, or a plain image.
//!
//! Every format becomes the same occupancy rows (top row first) in ROS's frame: the cell in
//! column `col` and row `row` (from the top) of a map with `R` rows has its centre at
//! x = ox + (col + ½)·c, y = oy + (R − row − ½)·c, with (ox, oy) the YAML's `origin`, or (0, 0).
//!
//! Reading follows Nav2's `map_io`: p = (255 − v)/255 (v/255 when `negate`), occupied when
//! p ≥ `occupied_thresh`, free when p ≤ `free_thresh`, unknown between (`trinary`, the default)
//! or, with `scale`, free unless occupied; `raw` takes the pixel as the occupancy (0–100, other
//! values unknown). In `trinary` and `scale` a pixel that is not fully opaque is unknown, as
//! there. Occupancies between free and occupied count as free, as in Nav2's static layer.
//!
//! ## Limitations
//! - A non-zero origin yaw is refused: the grid is axis-aligned in the map frame.
//! - A colour image is read as the mean of its red, green and blue (ROS 1 map_server's rule;
//!   Nav2 converts with GraphicsMagick's luma, which differs on coloured pixels only).
//! - A 16-bit PGM is scaled to 8 bits (v · 255 / 65535, rounded) and then read as above.
//! - MovingAI's water (`W`, passable only from water) is a wall here; swamp (`S`) and `G` are
//!   passable ground at the cost of any other free cell.

use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageDecoder, ImageReader};
use serde::Deserialize;

use super::grid::{Cell, Grid};
use crate::error::{Error, Result};
use crate::scenario::{MAX_MAP_SIDE, MapFormat, MapParams, UnknownCells};

/// The grid of a scenario's `[map]` — its ASCII rows, or the map file it names (resolved against
/// `base_dir`) — with the start and goal placed, and its cell size; the error names the key, the
/// file or the cell at fault.
pub fn load_map(map: &MapParams, base_dir: &Path) -> Result<(Grid, f64)> {
    let (mut grid, markers, cell_size_m) = match map.file_path(base_dir) {
        Some(path) => {
            let (grid, cell_size_m) = load(map, &path)?;
            (grid, None, cell_size_m)
        }
        None => {
            let (grid, markers) = Grid::parse_rows(&map.rows, map.mud_weight)
                .map_err(|message| Error::scenario("`map.rows`", message))?;
            (grid, Some(markers), map.cell_size_m)
        }
    };
    let (starts, goals) = markers.unzip();
    grid.start = grid.endpoint("map.start", map.start, starts, 'S', cell_size_m)?;
    grid.goal = grid.endpoint("map.goal", map.goal, goals, 'G', cell_size_m)?;
    Ok((grid, cell_size_m))
}

/// Reads the map file `map.file` names (resolved against `base_dir`) in its format: its grid
/// (start and goal not yet set) and its cell size.
pub fn load(map: &MapParams, path: &Path) -> Result<(Grid, f64)> {
    let format = match map.format {
        Some(format) => format,
        None => format_of(path)?,
    };
    match format {
        MapFormat::Ros => load_ros(map, path),
        MapFormat::Movingai => {
            let text = read_text(path)?;
            let (rows, cols, cells) = parse_movingai(&text).map_err(|m| bad(path, m))?;
            let grid = Grid::from_cells(rows, cols, cells, map.mud_weight, [0.0, 0.0]);
            Ok((grid, map.cell_size_m))
        }
        MapFormat::Image => {
            let threshold = map.wall_below;
            let grid = read_image(path)?.into_grid(map, [0.0, 0.0], |v, opaque| {
                opaque.then_some(f64::from(v) < threshold)
            });
            Ok((grid, map.cell_size_m))
        }
    }
}

fn format_of(path: &Path) -> Result<MapFormat> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("yaml" | "yml") => Ok(MapFormat::Ros),
        Some("map") => Ok(MapFormat::Movingai),
        Some("png" | "pgm") => Ok(MapFormat::Image),
        _ => Err(bad(
            path,
            "cannot tell the map's format from its extension (.yaml/.yml: ROS, .map: MovingAI, \
             .png: image): set `map.format` to \"ros\", \"movingai\" or \"image\"",
        )),
    }
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Map {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The largest map text read (bytes): a 4096 × 4096 MovingAI map is 16.8 MB.
const MAX_TEXT_BYTES: u64 = 64 << 20;

fn read_text(path: &Path) -> Result<String> {
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            return Err(bad(path, "not a regular file: name a map file"));
        }
        if meta.len() > MAX_TEXT_BYTES {
            return Err(bad(
                path,
                format!(
                    "{} bytes: larger than any map of at most {MAX_MAP_SIDE} × {MAX_MAP_SIDE} \
                     cells ({MAX_TEXT_BYTES} bytes at most)",
                    meta.len()
                ),
            ));
        }
    }
    let bytes = std::fs::read(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => bad(path, "no such file"),
        _ => bad(path, format!("cannot read it: {e}")),
    })?;
    String::from_utf8(bytes).map_err(|e| {
        bad(
            path,
            format!(
                "not text: invalid UTF-8 at byte {}",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// The keys of a map_server YAML that the map is read with.
#[derive(Debug, Deserialize)]
struct RosYaml {
    image: Option<String>,
    resolution: Option<f64>,
    origin: Option<Vec<f64>>,
    negate: Option<serde_yaml::Value>,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
}

/// How a map_server image's pixels become occupancies.
#[derive(Debug, Clone, Copy, PartialEq)]
enum RosMode {
    Trinary,
    Scale,
    Raw,
}

/// What a map_server YAML says, checked.
#[derive(Debug, Clone, PartialEq)]
struct RosMeta {
    image: PathBuf,
    resolution: f64,
    origin: [f64; 2],
    negate: bool,
    occupied_thresh: f64,
    free_thresh: f64,
    mode: RosMode,
}

fn parse_ros_yaml(text: &str, yaml_dir: &Path) -> Result<RosMeta, String> {
    let yaml: RosYaml = serde_yaml::from_str(text).map_err(|e| e.to_string())?;
    let image = yaml.image.filter(|i| !i.trim().is_empty()).ok_or(
        "no `image` key: name the PGM or PNG beside the YAML, e.g. image: map.pgm".to_string(),
    )?;
    let resolution = yaml
        .resolution
        .ok_or("no `resolution` key: give the metres a cell, e.g. resolution: 0.05")?;
    if !(resolution.is_finite() && (0.001..=1000.0).contains(&resolution)) {
        return Err(format!(
            "`resolution` = {resolution}: must be in [0.001, 1000] metres a cell"
        ));
    }
    let origin = match yaml.origin.as_deref() {
        None => [0.0, 0.0],
        Some(&[x, y, yaw]) => {
            if ![x, y, yaw].iter().all(|v| v.is_finite()) {
                return Err(format!("`origin` = {:?}: must be finite", [x, y, yaw]));
            }
            if yaw != 0.0 {
                return Err(format!(
                    "`origin` yaw = {yaw}: a rotated map is not supported (the grid is \
                     axis-aligned in the map frame); rotate the image and set the yaw to 0"
                ));
            }
            [x, y]
        }
        Some(other) => {
            return Err(format!(
                "`origin` has {} values: it must be [x, y, yaw]",
                other.len()
            ));
        }
    };
    let negate = match &yaml.negate {
        None => false,
        Some(serde_yaml::Value::Bool(b)) => *b,
        Some(serde_yaml::Value::Number(n)) if n.as_i64() == Some(0) => false,
        Some(serde_yaml::Value::Number(n)) if n.as_i64() == Some(1) => true,
        Some(other) => return Err(format!("`negate` = {other:?}: must be 0 or 1")),
    };
    let occupied_thresh = yaml.occupied_thresh.unwrap_or(0.65);
    let free_thresh = yaml.free_thresh.unwrap_or(0.25);
    for (key, value) in [
        ("occupied_thresh", occupied_thresh),
        ("free_thresh", free_thresh),
    ] {
        if !(0.0..=1.0).contains(&value) {
            return Err(format!("`{key}` = {value}: must be in [0, 1]"));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(format!(
            "`free_thresh` = {free_thresh} is not below `occupied_thresh` = {occupied_thresh}: \
             a pixel cannot be both free and occupied"
        ));
    }
    let mode = match yaml.mode.as_deref() {
        None | Some("trinary") => RosMode::Trinary,
        Some("scale") => RosMode::Scale,
        Some("raw") => RosMode::Raw,
        Some(other) => {
            return Err(format!(
                "`mode` = {other:?}: must be \"trinary\", \"scale\" or \"raw\""
            ));
        }
    };
    Ok(RosMeta {
        image: yaml_dir.join(image),
        resolution,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// map_server's occupancy of one pixel: `Some(true)` occupied, `Some(false)` free (or in
/// between), `None` unknown.
fn ros_occupancy(meta: &RosMeta, value: u8, opaque: bool) -> Option<bool> {
    if meta.mode == RosMode::Raw {
        return match value {
            0..=99 => Some(false),
            100 => Some(true),
            _ => None,
        };
    }
    // In single precision, as map_io computes it.
    let normalised = f32::from(value) / 255.0;
    let p = if meta.negate {
        normalised
    } else {
        1.0 - normalised
    };
    let occupied = p >= meta.occupied_thresh as f32;
    let free = p <= meta.free_thresh as f32;
    if !opaque {
        None
    } else if occupied {
        Some(true)
    } else if free || meta.mode == RosMode::Scale {
        Some(false)
    } else {
        None
    }
}

fn load_ros(map: &MapParams, path: &Path) -> Result<(Grid, f64)> {
    let text = read_text(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let meta = parse_ros_yaml(&text, dir).map_err(|m| bad(path, m))?;
    let grid = read_image(&meta.image)?.into_grid(map, meta.origin, |v, opaque| {
        ros_occupancy(&meta, v, opaque)
    });
    Ok((grid, meta.resolution))
}

/// An image's pixels as 8-bit grey values with whether each is fully opaque, top row first.
struct GreyPixels {
    width: usize,
    height: usize,
    values: Vec<(u8, bool)>,
}

impl GreyPixels {
    /// One cell a pixel: a wall where `occupied` says `Some(true)`, free for `Some(false)`, and
    /// for `None` (unknown) what `map.unknown` says.
    fn into_grid(
        self,
        map: &MapParams,
        origin_m: [f64; 2],
        occupied: impl Fn(u8, bool) -> Option<bool>,
    ) -> Grid {
        let unknown = match map.unknown {
            UnknownCells::Wall => Cell::Wall,
            UnknownCells::Free => Cell::Free,
        };
        let known: Vec<Option<bool>> = self
            .values
            .iter()
            .map(|&(v, opaque)| occupied(v, opaque))
            .collect();
        let cells = known
            .iter()
            .map(|&k| match k {
                Some(true) => Cell::Wall,
                Some(false) => Cell::Free,
                None => unknown,
            })
            .collect();
        Grid::from_cells(self.height, self.width, cells, map.mud_weight, origin_m)
            .with_unknown(known.iter().map(Option::is_none).collect())
    }
}

fn read_image(path: &Path) -> Result<GreyPixels> {
    let not_image =
        |e: &dyn std::fmt::Display| bad(path, format!("not a readable PGM or PNG image: {e}"));
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(bad(path, "not a regular file: name the map's image"));
    }
    let reader = ImageReader::open(path)
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => bad(path, "no such image file"),
            _ => bad(path, format!("cannot read it: {e}")),
        })?
        .with_guessed_format()
        .map_err(|e| bad(path, format!("cannot read it: {e}")))?;
    if reader.format().is_none() {
        return Err(bad(
            path,
            "not an image this reads (a PGM, P2 or P5, or a PNG)",
        ));
    }
    // The size first, from the header alone: a map over the limit is refused before its pixels
    // are allocated.
    let decoder = reader.into_decoder().map_err(|e| not_image(&e))?;
    let (width, height) = decoder.dimensions();
    let (width, height) = (width as usize, height as usize);
    if width == 0 || height == 0 || width > MAX_MAP_SIDE || height > MAX_MAP_SIDE {
        return Err(bad(
            path,
            format!(
                "the image is {width} × {height} pixels: a map has 1 to {MAX_MAP_SIDE} cells a \
                 side; crop or downsample it"
            ),
        ));
    }
    let image = DynamicImage::from_decoder(decoder).map_err(|e| not_image(&e))?;
    let values = match image {
        DynamicImage::ImageLuma8(img) => img.into_raw().into_iter().map(|v| (v, true)).collect(),
        DynamicImage::ImageLumaA8(img) => img
            .into_raw()
            .chunks_exact(2)
            .map(|p| (p[0], p[1] == 255))
            .collect(),
        DynamicImage::ImageLuma16(img) => img
            .into_raw()
            .into_iter()
            .map(|v| (scale_16_bit(v), true))
            .collect(),
        DynamicImage::ImageLumaA16(img) => img
            .into_raw()
            .chunks_exact(2)
            .map(|p| (scale_16_bit(p[0]), p[1] == u16::MAX))
            .collect(),
        other => {
            let has_alpha = other.color().has_alpha();
            other
                .into_rgba8()
                .into_raw()
                .chunks_exact(4)
                .map(|p| {
                    let sum = u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]);
                    (((sum + 1) / 3) as u8, !has_alpha || p[3] == 255)
                })
                .collect()
        }
    };
    Ok(GreyPixels {
        width,
        height,
        values,
    })
}

fn scale_16_bit(v: u16) -> u8 {
    ((u32::from(v) * 255 + 32767) / 65535) as u8
}

/// Parses a MovingAI `.map`: its header (`type octile`, `height`, `width`, `map`) and rows.
pub fn parse_movingai(text: &str) -> Result<(usize, usize, Vec<Cell>), String> {
    let mut lines = text.lines().enumerate();
    let mut header = |expect: &str| -> Result<String, String> {
        match lines.next() {
            Some((i, line)) => {
                let line = line.trim();
                let rest = line.strip_prefix(expect).ok_or_else(|| {
                    format!("line {}: expected `{expect} …`, found {line:?}", i + 1)
                })?;
                Ok(rest.trim().to_string())
            }
            None => Err(format!("the file ends before its `{expect}` line")),
        }
    };
    let kind = header("type")?;
    if kind != "octile" {
        return Err(format!(
            "line 1: map type {kind:?}: only `type octile` maps are read"
        ));
    }
    let side = |value: String, what: &str, line: usize| -> Result<usize, String> {
        let n: usize = value
            .parse()
            .map_err(|_| format!("line {line}: {what} {value:?} is not a whole number"))?;
        if !(1..=MAX_MAP_SIDE).contains(&n) {
            return Err(format!(
                "line {line}: {what} {n}: a map has 1 to {MAX_MAP_SIDE} cells a side"
            ));
        }
        Ok(n)
    };
    let height = side(header("height")?, "height", 2)?;
    let width = side(header("width")?, "width", 3)?;
    let rest = header("map")?;
    if !rest.is_empty() {
        return Err(format!("line 4: expected `map`, found `map {rest}`"));
    }
    let mut cells = Vec::with_capacity(width * height);
    for row in 0..height {
        let Some((i, line)) = lines.next() else {
            return Err(format!(
                "the map has {row} rows but its header says height {height}"
            ));
        };
        let line = line.trim_end_matches('\r');
        if line.chars().count() != width {
            return Err(format!(
                "line {}: row {row} has {} cells but the header says width {width}",
                i + 1,
                line.chars().count()
            ));
        }
        for (col, ch) in line.chars().enumerate() {
            cells.push(match ch {
                '.' | 'G' | 'S' => Cell::Free,
                '@' | 'O' | 'T' | 'W' => Cell::Wall,
                other => {
                    return Err(format!(
                        "line {}, column {}: unknown terrain {other:?} (MovingAI's are \
                         . G S passable, @ O T W not)",
                        i + 1,
                        col + 1
                    ));
                }
            });
        }
    }
    Ok((height, width, cells))
}

/// One problem of a MovingAI `.scen` file: start and goal as (x = column, y = row) and the
/// published optimal length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenProblem {
    /// The start (column, row).
    pub start: (usize, usize),
    /// The goal (column, row).
    pub goal: (usize, usize),
    /// The published optimal length (cells).
    pub optimal_length: f64,
}

/// Parses a MovingAI `.scen` (version 1): the map each line names, and its problems.
pub fn parse_scen(text: &str) -> Result<Vec<(String, ScenProblem)>, String> {
    let mut problems = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (i == 0 && line.starts_with("version")) {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 9 {
            return Err(format!(
                "line {}: {} fields, expected 9 (bucket, map, width, height, start x, start y, \
                 goal x, goal y, optimal length)",
                i + 1,
                fields.len()
            ));
        }
        let number = |k: usize| -> Result<usize, String> {
            fields[k].parse().map_err(|_| {
                format!(
                    "line {}: field {} {:?} is not a whole number",
                    i + 1,
                    k + 1,
                    fields[k]
                )
            })
        };
        let optimal_length: f64 = fields[8].parse().map_err(|_| {
            format!(
                "line {}: optimal length {:?} is not a number",
                i + 1,
                fields[8]
            )
        })?;
        problems.push((
            fields[1].to_string(),
            ScenProblem {
                start: (number(4)?, number(5)?),
                goal: (number(6)?, number(7)?),
                optimal_length,
            },
        ));
    }
    Ok(problems)
}

/// How a MovingAI `.scen` file's problems came out.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ScenCheck {
    /// The maps the problems name.
    pub maps: Vec<String>,
    /// How many problems there were.
    pub problems: usize,
    /// Problems whose cost is within 1e-4 of the published optimal length.
    pub matched: usize,
    /// The largest |cost − optimal length|.
    pub worst_difference: f64,
    /// The problems that did not match: (line's map, start, goal, cost or None, optimal).
    pub mismatches: Vec<(String, CellIndexXY, CellIndexXY, Option<f64>, f64)>,
}

/// A MovingAI position: (x = column, y = row from the top).
pub type CellIndexXY = (usize, usize);

/// Plans every problem of the `.scen` at `path` on the map its lines name (beside the `.scen`,
/// by its path or its file name) with no clearance, and compares each cost with the published
/// optimal length.
pub fn check_scen(path: &Path, cut_corners: bool) -> Result<ScenCheck> {
    use super::costmap::{Clearance, Costmap};
    let text = read_text(path)?;
    let problems = parse_scen(&text).map_err(|m| bad(path, m))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut check = ScenCheck::default();
    let mut loaded: Option<(String, Costmap)> = None;
    for (map, problem) in problems {
        if loaded.as_ref().is_none_or(|(name, _)| *name != map) {
            let direct = dir.join(&map);
            let beside = dir.join(Path::new(&map).file_name().unwrap_or_default());
            let map_path = if direct.is_file() { direct } else { beside };
            let text = read_text(&map_path)?;
            let (rows, cols, cells) = parse_movingai(&text).map_err(|m| bad(&map_path, m))?;
            let grid = Grid::from_cells(rows, cols, cells, 1.0, [0.0, 0.0]);
            check.maps.push(map.clone());
            loaded = Some((map.clone(), Costmap::new(&grid, 1.0, &Clearance::NONE)));
        }
        let Some((_, costmap)) = &loaded else {
            continue;
        };
        let ((sx, sy), (gx, gy)) = (problem.start, problem.goal);
        let inside = |x: usize, y: usize| x < costmap.cols && y < costmap.rows;
        if !inside(sx, sy) || !inside(gx, gy) {
            return Err(bad(
                path,
                format!(
                    "a problem from ({sx}, {sy}) to ({gx}, {gy}) lies off its {} × {} map {map}",
                    costmap.cols, costmap.rows
                ),
            ));
        }
        let cost = super::astar::search(costmap, (sy, sx), (gy, gx), cut_corners).map(|p| p.cost);
        check.problems += 1;
        let difference = cost.map_or(f64::INFINITY, |c| (c - problem.optimal_length).abs());
        check.worst_difference = check.worst_difference.max(difference);
        if difference <= 1e-4 {
            check.matched += 1;
        } else {
            check.mismatches.push((
                map.clone(),
                problem.start,
                problem.goal,
                cost,
                problem.optimal_length,
            ));
        }
    }
    Ok(check)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(text: &str) -> Result<RosMeta, String> {
        parse_ros_yaml(text, Path::new("maps"))
    }

    #[test]
    fn ros_yaml_keys_are_read_with_map_servers_defaults() {
        let m = meta(
            "image: depot.pgm\nmode: trinary\nresolution: 0.05\norigin: [-15.1, -25, 0]\n\
             negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.1\n",
        )
        .unwrap();
        assert_eq!(m.image, Path::new("maps/depot.pgm"));
        assert_eq!((m.resolution, m.origin), (0.05, [-15.1, -25.0]));
        assert_eq!((m.negate, m.mode), (false, RosMode::Trinary));
        let m = meta("image: a.png\nresolution: 1\nnegate: true\nmode: raw\n").unwrap();
        assert!(m.negate);
        assert_eq!((m.occupied_thresh, m.free_thresh), (0.65, 0.25));
        assert_eq!(m.mode, RosMode::Raw);
    }

    #[test]
    fn bad_ros_yaml_names_the_key() {
        for (text, key) in [
            ("resolution: 0.05\n", "image"),
            ("image: a.pgm\n", "resolution"),
            (
                "image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0.5]\n",
                "yaw",
            ),
            ("image: a.pgm\nresolution: 0.05\norigin: [0, 0]\n", "origin"),
            (
                "image: a.pgm\nresolution: 0.05\nfree_thresh: 1.5\n",
                "free_thresh",
            ),
            (
                "image: a.pgm\nresolution: 0.05\noccupied_thresh: -1\n",
                "occupied_thresh",
            ),
            (
                "image: a.pgm\nresolution: 0.05\nfree_thresh: 0.7\noccupied_thresh: 0.6\n",
                "free_thresh",
            ),
            ("image: a.pgm\nresolution: 0.05\nmode: fancy\n", "mode"),
            ("image: a.pgm\nresolution: 0.05\nnegate: 2\n", "negate"),
            ("image: a.pgm\nresolution: -1\n", "resolution"),
            ("image: [\n", "line"),
        ] {
            let e = meta(text).unwrap_err();
            assert!(e.contains(key), "{text:?}: {e}");
        }
    }

    #[test]
    fn pixels_read_as_map_server_reads_them() {
        let m = meta("image: a.pgm\nresolution: 0.05\nfree_thresh: 0.196\n").unwrap();
        // 0 is black: occupied. 254 is white: free. 205, ROS's grey, is unknown here.
        assert_eq!(ros_occupancy(&m, 0, true), Some(true));
        assert_eq!(ros_occupancy(&m, 254, true), Some(false));
        assert_eq!(ros_occupancy(&m, 205, true), None);
        assert_eq!(
            ros_occupancy(&m, 254, false),
            None,
            "transparent is unknown"
        );
        // p = (255 - 89)/255 = 0.651 ≥ 0.65; p(90) = 0.647.
        assert_eq!(ros_occupancy(&m, 89, true), Some(true));
        assert_eq!(ros_occupancy(&m, 90, true), None);
        let negated = RosMeta {
            negate: true,
            ..m.clone()
        };
        assert_eq!(ros_occupancy(&negated, 255, true), Some(true));
        assert_eq!(ros_occupancy(&negated, 0, true), Some(false));
        let scale = RosMeta {
            mode: RosMode::Scale,
            ..m.clone()
        };
        assert_eq!(ros_occupancy(&scale, 205, true), Some(false));
        let raw = RosMeta {
            mode: RosMode::Raw,
            ..m
        };
        assert_eq!(ros_occupancy(&raw, 100, true), Some(true));
        assert_eq!(ros_occupancy(&raw, 50, true), Some(false));
        assert_eq!(ros_occupancy(&raw, 255, true), None);
    }

    #[test]
    fn movingai_terrain_is_read_as_published() {
        let (rows, cols, cells) =
            parse_movingai("type octile\nheight 2\nwidth 4\nmap\n.GS@\nOTW.\n").unwrap();
        assert_eq!((rows, cols), (2, 4));
        use Cell::{Free as F, Wall as W};
        assert_eq!(cells, [F, F, F, W, W, W, W, F]);
        for (text, needle) in [
            ("type hex\nheight 1\nwidth 1\nmap\n.\n", "octile"),
            ("type octile\nheight x\nwidth 1\nmap\n.\n", "height"),
            ("type octile\nheight 1\nwidth 2\nmap\n.\n", "width 2"),
            ("type octile\nheight 2\nwidth 1\nmap\n.\n", "height 2"),
            ("type octile\nheight 1\nwidth 1\nmap\n?\n", "'?'"),
            ("type octile\nheight 5000\nwidth 1\nmap\n", "4096"),
            ("type octile\n", "height"),
        ] {
            let e = parse_movingai(text).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn scen_lines_give_problems() {
        let problems =
            parse_scen("version 1\n7\tr.map\t32\t32\t5\t16\t31\t24\t31.31370850\n").unwrap();
        assert_eq!(problems.len(), 1);
        assert_eq!(problems[0].0, "r.map");
        assert_eq!(problems[0].1.start, (5, 16));
        assert_eq!(problems[0].1.optimal_length, 31.3137085);
        assert!(parse_scen("version 1\n7 r.map 32\n").is_err());
    }

    #[test]
    fn sixteen_bit_values_scale_to_eight() {
        assert_eq!(scale_16_bit(0), 0);
        assert_eq!(scale_16_bit(65535), 255);
        assert_eq!(scale_16_bit(32896), 128);
    }
}
