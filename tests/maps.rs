//! Map files end to end: ROS map_server YAML with PGM (P5 and P2) and PNG images, MovingAI maps
//! and their `.scen` problems, plain images, start and goal in metres, clearance, and every bad
//! input as an exit-2 error that names the file or key.

use std::path::{Path, PathBuf};
mod common;

use common::{input_error, pathreel};

use pathreel::plan::{Cell, Clearance, Costmap, Grid};
use pathreel::{Plan, RobotKind, Scenario};

/// A `w` × `h` grey image: a free floor (254) with `walls` (col, row from the top) black and
/// `unknown` cells grey (205).
fn pixels(w: usize, h: usize, walls: &[(usize, usize)], unknown: &[(usize, usize)]) -> Vec<u8> {
    let mut px = vec![254u8; w * h];
    for &(c, r) in walls {
        px[r * w + c] = 0;
    }
    for &(c, r) in unknown {
        px[r * w + c] = 205;
    }
    px
}

fn write_pgm_p5(path: &Path, w: usize, h: usize, px: &[u8]) {
    let mut bytes = format!("P5\n# written by the test\n{w} {h}\n255\n").into_bytes();
    bytes.extend_from_slice(px);
    std::fs::write(path, bytes).unwrap();
}

fn write_pgm_p2(path: &Path, w: usize, h: usize, px: &[u8]) {
    let mut text = format!("P2\n{w} {h}\n255\n");
    for row in px.chunks(w) {
        let row: Vec<String> = row.iter().map(u8::to_string).collect();
        text.push_str(&row.join(" "));
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

/// A ROS map in `dir`: 40 × 30 cells at 0.1 m, origin (-1.5, 2.0), a wall across columns 20
/// rows 5..30 (from the top) and two unknown cells.
fn ros_map(dir: &Path, image: &str, extra: &str) -> PathBuf {
    let (w, h) = (40, 30);
    let walls: Vec<(usize, usize)> = (5..30).map(|r| (20, r)).collect();
    let px = pixels(w, h, &walls, &[(3, 3), (4, 3)]);
    let image_path = dir.join(image);
    if image.ends_with(".png") {
        image::GrayImage::from_raw(w as u32, h as u32, px)
            .unwrap()
            .save(&image_path)
            .unwrap();
    } else if extra.contains("# P2") {
        write_pgm_p2(&image_path, w, h, &px);
    } else {
        write_pgm_p5(&image_path, w, h, &px);
    }
    let yaml = dir.join("map.yaml");
    std::fs::write(
        &yaml,
        format!(
            "image: {image}\nresolution: 0.1\norigin: [-1.5, 2.0, 0.0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"
        ),
    )
    .unwrap();
    yaml
}

fn scenario_for(dir: &Path, map_key_lines: &str) -> PathBuf {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, format!("[map]\n{map_key_lines}\n")).unwrap();
    path
}

fn load(path: &Path) -> pathreel::Result<Scenario> {
    pathreel::run::load_scenario(Some(path), &[])
}

#[test]
fn a_ros_map_lands_in_ros_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    ros_map(dir.path(), "map.pgm", "");
    let path = scenario_for(
        dir.path(),
        "file = \"map.yaml\"\nstart = [-1.0, 3.0]\ngoal = [1.2, 3.0]\n\
         [planner]\ninflation_radius_m = 0.15\ncost_radius_m = 0.4\n\
         [robot]\nfootprint_m = [0.2, 0.15]",
    );
    let scenario = load(&path).unwrap();
    let plan = Plan::from_scenario(&scenario).unwrap();
    assert_eq!((plan.grid.rows(), plan.grid.cols()), (30, 40));
    assert_eq!(plan.cell_size_m, 0.1);
    assert_eq!(plan.bounds_m(), [-1.5, 2.0, -1.5 + 4.0, 2.0 + 3.0]);
    // The formula of the map frame: x = ox + (col + ½)·c, y = oy + (R − row − ½)·c.
    let [x, y] = plan.grid.cell_centre((29, 0), 0.1);
    assert!((x - -1.45).abs() < 1e-12 && (y - 2.05).abs() < 1e-12);
    assert_eq!(plan.grid.cell_at([-1.0, 3.0], 0.1), Some((19, 5)));
    assert_eq!(plan.grid.cell((10, 20)), Cell::Wall);
    assert_eq!(
        plan.grid.cell((3, 3)),
        Cell::Wall,
        "unknown is a wall by default"
    );
    // The exact start and goal are the first and last waypoints; the path goes round the wall's
    // top end (rows 0..5), so it climbs above y = 4.5.
    assert_eq!(plan.waypoints[0], [-1.0, 3.0]);
    assert_eq!(plan.goal(), [1.2, 3.0]);
    assert!(
        plan.waypoints.iter().any(|p| p[1] > 4.5),
        "{:?}",
        plan.waypoints
    );
    // The ideal robot (a small one: the map is 4 × 3 m) follows it closed loop, and reaches
    // without touching a wall.
    let record = pathreel::run::execute(
        &pathreel::RunSpec::new("ideal", RobotKind::Ideal, pathreel::Mode::Closed, &[]),
        &scenario,
    )
    .unwrap();
    let m = &record.trace.metrics;
    assert!(m.reached && m.wall_contact_steps == 0, "{m:?}");
}

#[test]
fn p2_p5_and_png_images_give_the_same_grid_and_unknown_can_be_free() {
    let grids: Vec<Grid> = [("map.pgm", ""), ("map.pgm", "# P2\n"), ("map.png", "")]
        .iter()
        .map(|(image, extra)| {
            let dir = tempfile::tempdir().unwrap();
            ros_map(dir.path(), image, extra);
            let path = scenario_for(
                dir.path(),
                "file = \"map.yaml\"\nstart = [-1.0, 3.0]\ngoal = [1.2, 3.0]",
            );
            let scenario = load(&path).unwrap();
            pathreel::plan::load_map(&scenario.map, &scenario.base_dir)
                .unwrap()
                .0
        })
        .collect();
    assert_eq!(grids[0], grids[1]);
    assert_eq!(grids[0], grids[2]);
    let dir = tempfile::tempdir().unwrap();
    ros_map(dir.path(), "map.pgm", "");
    let path = scenario_for(
        dir.path(),
        "file = \"map.yaml\"\nstart = [-1.0, 3.0]\ngoal = [1.2, 3.0]\nunknown = \"free\"",
    );
    let scenario = load(&path).unwrap();
    let (grid, _) = pathreel::plan::load_map(&scenario.map, &scenario.base_dir).unwrap();
    assert_eq!(grid.cell((3, 3)), Cell::Free);
}

#[test]
fn an_image_map_takes_dark_pixels_as_walls() {
    let dir = tempfile::tempdir().unwrap();
    let mut img = image::GrayImage::from_pixel(10, 6, image::Luma([255]));
    img.put_pixel(4, 2, image::Luma([100]));
    img.put_pixel(5, 2, image::Luma([200]));
    img.save(dir.path().join("floor.png")).unwrap();
    let path = scenario_for(
        dir.path(),
        "file = \"floor.png\"\ncell_size_m = 0.5\nwall_below = 150\nstart = [0.25, 0.25]\n\
         goal = [4.75, 2.75]",
    );
    let scenario = load(&path).unwrap();
    let (grid, size) = pathreel::plan::load_map(&scenario.map, &scenario.base_dir).unwrap();
    assert_eq!(size, 0.5);
    assert_eq!(grid.cell((2, 4)), Cell::Wall);
    assert_eq!(grid.cell((2, 5)), Cell::Free);
    assert_eq!(grid.cells().iter().filter(|&&c| c == Cell::Wall).count(), 1);
}

/// Dijkstra from the `pathfinding` crate on the same moves: an independent optimum.
fn dijkstra_cost(grid: &Grid, start: (usize, usize), goal: (usize, usize)) -> Option<f64> {
    use ordered_float::OrderedFloat;
    let free = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < grid.rows()
            && (c as usize) < grid.cols()
            && grid.cell((r as usize, c as usize)) != Cell::Wall
    };
    let successors = |&(r, c): &(isize, isize)| {
        let mut next = Vec::new();
        for dr in -1..=1 {
            for dc in -1..=1 {
                let diagonal = dr != 0 && dc != 0;
                if (dr, dc) == (0, 0) || !free(r + dr, c + dc) {
                    continue;
                }
                if diagonal && (!free(r + dr, c) || !free(r, c + dc)) {
                    continue;
                }
                let step = if diagonal {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                next.push(((r + dr, c + dc), OrderedFloat(step)));
            }
        }
        next
    };
    let goal = (goal.0 as isize, goal.1 as isize);
    pathfinding::directed::dijkstra::dijkstra(
        &(start.0 as isize, start.1 as isize),
        successors,
        |&p| p == goal,
    )
    .map(|(_, cost)| cost.0)
}

#[test]
fn movingai_problems_cost_their_optimal_length() {
    // A seeded maze-like map: walls drawn at random, with terrain of every MovingAI kind.
    let (w, h) = (48, 40);
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize
    };
    let mut rows = Vec::new();
    for _ in 0..h {
        let row: String = (0..w)
            .map(|_| match next() % 20 {
                0..=3 => '@',
                4 => 'T',
                5 => 'S',
                6 => 'G',
                _ => '.',
            })
            .collect();
        rows.push(row);
    }
    let text = format!(
        "type octile\nheight {h}\nwidth {w}\nmap\n{}\n",
        rows.join("\n")
    );
    let (r, c, cells) = pathreel::plan::map_file::parse_movingai(&text).unwrap();
    let grid = Grid::from_cells(r, c, cells, 1.0, [0.0, 0.0]);
    let mut problems = Vec::new();
    while problems.len() < 60 {
        let (sx, sy, gx, gy) = (next() % w, next() % h, next() % w, next() % h);
        if grid.cell((sy, sx)) == Cell::Wall || grid.cell((gy, gx)) == Cell::Wall {
            continue;
        }
        if let Some(cost) = dijkstra_cost(&grid, (sy, sx), (gy, gx)) {
            problems.push(format!(
                "0\tgrid.map\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t{cost:.8}"
            ));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("grid.map"), &text).unwrap();
    let scen = dir.path().join("grid.map.scen");
    std::fs::write(&scen, format!("version 1\n{}\n", problems.join("\n"))).unwrap();
    let out = pathreel(&["plan", "--scen", scen.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("60 of 60"), "{stdout}");
    // A wrong published length is reported, with exit 1.
    let wrong = problems[0].rsplit_once('\t').unwrap().0.to_string() + "\t1.0";
    std::fs::write(&scen, format!("version 1\n{wrong}\n")).unwrap();
    let out = pathreel(&["plan", "--scen", scen.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("differs"));
}

#[test]
fn clearance_keeps_paths_off_walls_and_the_ascii_map_keeps_none() {
    let rows: Vec<String> = [
        "S.........",
        "..........",
        "####......",
        "..........",
        ".........G",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let grid = Grid::parse(&rows, 3.0).unwrap();
    let clearance = Clearance {
        inflation_radius_m: 1.1,
        cost_radius_m: 3.0,
        cost_scaling: 3.0,
        cost_weight: 4.0,
    };
    let costs = Costmap::new(&grid, 1.0, &clearance);
    let path = pathreel::plan::astar(&grid, &costs, false).unwrap();
    for &cell in &path.cells {
        assert!(costs.passable(cell), "{cell:?}");
    }
    assert!(!path.cells.contains(&(1, 2)) && !path.cells.contains(&(3, 1)));
    let article = Scenario::article().unwrap();
    assert_eq!(
        article.planner.effective(false),
        (0.0, 0.0, pathreel::scenario::Smoothing::None)
    );
}

#[test]
fn the_husky_crosses_our_warehouse_without_touching_a_wall() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/warehouse.toml");
    let scenario = load(&path).unwrap();
    let plan = Plan::from_scenario(&scenario).unwrap();
    assert_eq!((plan.grid.cols(), plan.grid.rows()), (640, 840));
    assert_eq!(
        plan,
        Plan::from_scenario(&scenario).unwrap(),
        "the same plan twice"
    );
    let run = |spec: &pathreel::RunSpec| pathreel::run::execute(spec, &scenario).unwrap();
    let closed = &scenario.runs[1];
    let (a, b) = (run(closed), run(closed));
    assert_eq!(a.trace, b.trace, "bit-identical runs");
    let m = &a.trace.metrics;
    assert!(m.reached, "{m:?}");
    assert_eq!(m.wall_contact_steps, 0);
    assert!(m.goal_error_m < 0.1);
}

#[test]
fn bad_map_files_are_input_errors_naming_the_file_or_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Each case: the YAML, the scenario's other [map] keys, what the error must name.
    let scenario = |yaml: &str, keys: &str| {
        std::fs::write(d.join("m.yaml"), yaml).unwrap();
        let keys = if keys.contains("start") {
            keys.to_string()
        } else {
            format!("start = [0.5, 0.5]\n{keys}")
        };
        let path = scenario_for(d, &format!("file = \"m.yaml\"\ngoal = [1.5, 0.5]\n{keys}"));
        path.display().to_string()
    };
    let expect = |yaml: &str, keys: &str, needle: &str| {
        let path = scenario(yaml, keys);
        let e = input_error(&["plan", "--scenario", &path]);
        assert!(e.contains(needle), "{needle}: {e}");
        e
    };
    write_pgm_p5(&d.join("ok.pgm"), 30, 10, &pixels(30, 10, &[], &[]));
    let base = "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";
    expect("resolution: 0.1\n", "", "`image`");
    expect("image: ok.pgm\n", "", "`resolution`");
    expect("image: missing.pgm\nresolution: 0.1\n", "", "missing.pgm");
    expect("image: m.yaml\nresolution: 0.1\n", "", "not");
    expect(
        &format!("{base}free_thresh: 0.8\noccupied_thresh: 0.7\n"),
        "",
        "free_thresh",
    );
    expect(
        &format!("{base}occupied_thresh: 1.5\n"),
        "",
        "occupied_thresh",
    );
    expect(
        "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0.3]\n",
        "",
        "yaw",
    );
    expect(base, "rows = [\"S.G\"]", "both given");
    expect(base, "start = [50.0, 0.5]", "off the map");
    // A map file without a start: say which key to give.
    std::fs::write(d.join("m.yaml"), base).unwrap();
    let nostart = scenario_for(d, "file = \"m.yaml\"\ngoal = [1.5, 0.5]");
    let e = input_error(&["plan", "--scenario", nostart.to_str().unwrap()]);
    assert!(e.contains("map.start"), "{e}");
    // Over the limit, from the header alone: refused before the pixels are read.
    std::fs::write(d.join("huge.pgm"), "P5\n5000 10\n255\n").unwrap();
    let e = expect("image: huge.pgm\nresolution: 0.1\n", "", "5000");
    assert!(e.contains("4096"), "{e}");
    // A 30 × 10 image with a wall down the whole of column `col`.
    let wall_down = |name: &str, col: usize| {
        let walls: Vec<(usize, usize)> = (0..10).map(|r| (col, r)).collect();
        write_pgm_p5(&d.join(name), 30, 10, &pixels(30, 10, &walls, &[]));
    };
    // A start inside a wall names the point, its cell and the nearest usable cell.
    wall_down("wall.pgm", 5);
    let e = expect(
        "image: wall.pgm\nresolution: 0.1\n",
        "start = [0.55, 0.5]\n[planner]\ninflation_radius_m = 0.0",
        "inside a wall",
    );
    assert!(e.contains("map.start") && e.contains("col 5"), "{e}");
    assert!(e.contains("nearest"), "{e}");
    // Inside the clearance: named with the key that forbids it.
    expect(
        "image: wall.pgm\nresolution: 0.1\n",
        "start = [0.25, 0.5]",
        "inflation_radius_m",
    );
    // A wall across the whole map: no path, named in metres with the clearance.
    wall_down("cut.pgm", 10);
    let e = expect(
        "image: cut.pgm\nresolution: 0.1\n",
        "start = [0.5, 0.5]\n[planner]\ninflation_radius_m = 0.2",
        "no path from [0.5, 0.5]",
    );
    assert!(
        e.contains("inflation_radius_m") && e.contains("[1.5, 0.5]"),
        "{e}"
    );
    // A MovingAI map with a bad character names its line and column.
    std::fs::write(
        d.join("g.map"),
        "type octile\nheight 1\nwidth 3\nmap\n.x.\n",
    )
    .unwrap();
    let path = scenario_for(d, "file = \"g.map\"\nstart = [0.5, 0.5]\ngoal = [2.5, 0.5]");
    let e = input_error(&["plan", "--scenario", path.to_str().unwrap()]);
    assert!(e.contains("g.map") && e.contains("line 5, column 2"), "{e}");
}
