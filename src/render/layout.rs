//! Panel layouts: which panels a frame has and where they sit. Pure arithmetic, no adapter.
//!
//! A layout is rows of panels, top row first; each row is split across the frame's width (by
//! weight: a wide map may get a wider panel), the rows share its height evenly. As text (the
//! `--layout` grammar): rows separated by `/`, panels by `,`, each panel `chase`, `map` or
//! `plot` (distance to the path; `plot:heading` for the heading error), e.g. `chase,map,chase`
//! or `chase,map/chase,plot`; the n-th `chase` shows the n-th run
//! that has a chase panel. `auto` picks by the number of chase panels (see [`Layout::auto`]);
//! `three`, `two` and `map` are the older names of `chase,map,chase`, `chase,chase` and `map`.

/// What one panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Panel {
    /// A chase camera behind the next run with a chase panel.
    Chase,
    /// The top-down map with every run.
    Map,
    /// Each run's distance to the planned path (or heading error) over time, growing with
    /// the clip.
    Plot(PlotKind),
}

/// What a plot panel plots, for every run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    /// The distance to the planned path (m).
    Distance,
    /// The heading error against the planned path's nearest segment (degrees).
    Heading,
}

/// A panel placed in the frame: what it shows and its rectangle (x, y, w, h) in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PanelKind {
    /// The chase camera of the comparison's run with this index.
    Chase(usize),
    /// The top-down map with every run.
    Map,
    /// A plot of every run against time.
    Plot(PlotKind),
}

/// The most chase panels a comparison has.
pub const MAX_CHASE_PANELS: usize = 6;
/// Each panel's side at the default frame size (pixels).
pub const PANEL_PX: u32 = 480;

/// Rows of panels, or `Auto`: chosen by the number of chase panels.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Layout {
    /// Chosen from the number of chase panels.
    #[default]
    Auto,
    /// Rows of panels, top row first.
    Rows(Vec<Vec<Panel>>),
}

impl Layout {
    /// Parses the `--layout` grammar (see the module documentation).
    pub fn parse(text: &str) -> Result<Layout, String> {
        let text = text.trim();
        let rows = match text {
            "auto" => return Ok(Layout::Auto),
            "three" => "chase,map,chase",
            "two" => "chase,chase",
            other => other,
        };
        let mut parsed = Vec::new();
        for (r, row) in rows.split('/').enumerate() {
            let mut panels = Vec::new();
            for name in row.split(',') {
                panels.push(match name.trim() {
                    "chase" => Panel::Chase,
                    "map" => Panel::Map,
                    "plot" | "plot:distance" => Panel::Plot(PlotKind::Distance),
                    "plot:heading" => Panel::Plot(PlotKind::Heading),
                    "" => return Err(format!("row {} of {text:?} has an empty panel", r + 1)),
                    other => {
                        return Err(format!(
                            "unknown panel {other:?} in {text:?}: panels are chase, map and plot \
                             (or plot:heading) (rows separated by '/', panels by ','), or use \
                             auto, three, two"
                        ));
                    }
                });
            }
            parsed.push(panels);
        }
        Ok(Layout::Rows(parsed))
    }

    /// The default arrangement for `chases` chase panels: 1 → chase, map; 2 → chase, map,
    /// chase; 3 → a 2 × 2 grid; 4 and 5 → 3 × 2 (the spare cell shows the plot); 6 → 4 × 2
    /// (likewise). No chase panel: the map alone.
    pub fn auto(chases: usize) -> Vec<Vec<Panel>> {
        use Panel::{Chase as C, Map as M};
        const P: Panel = Panel::Plot(PlotKind::Distance);
        match chases {
            0 => vec![vec![M]],
            1 => vec![vec![C, M]],
            2 => vec![vec![C, M, C]],
            3 => vec![vec![C, M], vec![C, C]],
            4 => vec![vec![C, M, C], vec![C, P, C]],
            5 => vec![vec![C, M, C], vec![C, C, C]],
            _ => vec![vec![C, C, M, C], vec![C, C, P, C]],
        }
    }

    /// The rows for a comparison with `chases` chase panels.
    pub fn rows(&self, chases: usize) -> Vec<Vec<Panel>> {
        match self {
            Layout::Auto => Self::auto(chases),
            Layout::Rows(rows) => rows.clone(),
        }
    }

    /// How many chase panels the rows have.
    pub fn chase_panels(rows: &[Vec<Panel>]) -> usize {
        rows.iter()
            .flatten()
            .filter(|&&p| p == Panel::Chase)
            .count()
    }

    /// The default frame size for these rows: [`PANEL_PX`] square panels, the widest row
    /// setting the width (a wider map panel counts as `map_weight` panels).
    pub fn default_size(rows: &[Vec<Panel>], map_weight: f64) -> (u32, u32) {
        let widest = rows
            .iter()
            .map(|row| row.iter().map(|&p| weight(p, map_weight)).sum::<f64>())
            .fold(0.0, f64::max);
        (
            (widest * f64::from(PANEL_PX)).round().max(1.0) as u32,
            PANEL_PX * rows.len().max(1) as u32,
        )
    }
}

fn weight(panel: Panel, map_weight: f64) -> f64 {
    match panel {
        Panel::Map => map_weight,
        Panel::Chase | Panel::Plot(_) => 1.0,
    }
}

/// How much wider than square a map panel is for a map `aspect` (width / height) wide: as wide
/// as the map, between one and two panels.
pub fn map_weight(aspect: f64) -> f64 {
    if aspect.is_finite() {
        aspect.clamp(1.0, 2.0)
    } else {
        1.0
    }
}

/// Places `rows` in a `width` × `height` frame: rows share the height evenly, each row's panels
/// its width by weight, as evenly as whole pixels allow (every pixel belongs to one panel). The
/// n-th chase panel shows run n. A frame too small for a panel drops it.
pub fn place(
    rows: &[Vec<Panel>],
    width: u32,
    height: u32,
    map_weight: f64,
) -> Vec<(PanelKind, [u32; 4])> {
    let mut placed = Vec::new();
    let mut chase = 0;
    let row_count = (rows.len() as u32).min(height.max(1));
    for (r, row) in rows.iter().take(row_count as usize).enumerate() {
        let (y0, y1) = (
            height * r as u32 / row_count,
            height * (r as u32 + 1) / row_count,
        );
        let weights: Vec<f64> = row.iter().map(|&p| weight(p, map_weight)).collect();
        let total: f64 = weights.iter().sum();
        let mut before = 0.0;
        for (&panel, &w) in row.iter().zip(&weights) {
            let x0 = (f64::from(width) * before / total).round() as u32;
            before += w;
            let x1 = (f64::from(width) * before / total).round() as u32;
            let kind = match panel {
                Panel::Chase => {
                    chase += 1;
                    PanelKind::Chase(chase - 1)
                }
                Panel::Map => PanelKind::Map,
                Panel::Plot(plot) => PanelKind::Plot(plot),
            };
            if x1 > x0 && y1 > y0 {
                placed.push((kind, [x0, y0, x1 - x0, y1 - y0]));
            }
        }
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(placed: &[(PanelKind, [u32; 4])]) -> u32 {
        placed.iter().map(|(_, r)| r[2] * r[3]).sum()
    }

    #[test]
    fn the_old_names_parse_to_the_old_layouts() {
        use Panel::*;
        assert_eq!(
            Layout::parse("three").unwrap(),
            Layout::Rows(vec![vec![Chase, Map, Chase]])
        );
        assert_eq!(
            Layout::parse("two").unwrap(),
            Layout::Rows(vec![vec![Chase, Chase]])
        );
        assert_eq!(Layout::parse("map").unwrap(), Layout::Rows(vec![vec![Map]]));
        assert_eq!(Layout::parse("auto").unwrap(), Layout::Auto);
        assert_eq!(
            Layout::parse(" chase, map / plot ").unwrap(),
            Layout::Rows(vec![vec![Chase, Map], vec![Plot(PlotKind::Distance)]])
        );
        assert_eq!(
            Layout::parse("plot:heading").unwrap(),
            Layout::Rows(vec![vec![Plot(PlotKind::Heading)]])
        );
    }

    #[test]
    fn bad_layouts_say_what_is_allowed() {
        let e = Layout::parse("chase,camera").unwrap_err();
        assert!(
            e.contains("camera") && e.contains("chase, map and plot"),
            "{e}"
        );
        assert!(Layout::parse("chase,,map").unwrap_err().contains("empty"));
        assert!(Layout::parse("").is_err());
    }

    #[test]
    fn auto_layouts_for_every_count_of_chase_panels() {
        for n in 0..=MAX_CHASE_PANELS {
            let rows = Layout::auto(n);
            assert_eq!(Layout::chase_panels(&rows), n, "{n}");
            assert_eq!(
                rows.iter().flatten().filter(|&&p| p == Panel::Map).count(),
                1,
                "one map: {n}"
            );
        }
        assert_eq!(Layout::default_size(&Layout::auto(2), 1.0), (1440, 480));
        assert_eq!(Layout::default_size(&Layout::auto(1), 1.0), (960, 480));
        assert_eq!(Layout::default_size(&Layout::auto(3), 1.0), (960, 960));
        assert_eq!(Layout::default_size(&Layout::auto(4), 1.0), (1440, 960));
        assert_eq!(Layout::default_size(&Layout::auto(6), 1.0), (1920, 960));
        assert_eq!(Layout::default_size(&Layout::auto(2), 2.0), (1920, 480));
    }

    #[test]
    fn panels_tile_the_frame_exactly_even_at_odd_sizes() {
        for n in 0..=MAX_CHASE_PANELS {
            for (w, h) in [(1440, 480), (320, 107), (1001, 333), (7, 5)] {
                let placed = place(&Layout::auto(n), w, h, 1.3);
                assert_eq!(area(&placed), w * h, "{n} chases at {w}×{h}");
                let chases: Vec<usize> = placed
                    .iter()
                    .filter_map(|(k, _)| match k {
                        PanelKind::Chase(i) => Some(*i),
                        _ => None,
                    })
                    .collect();
                assert_eq!(chases, (0..n).collect::<Vec<_>>(), "{n} chases at {w}×{h}");
            }
        }
        let three = place(&Layout::auto(2), 320, 107, 1.0);
        assert_eq!(three[1].0, PanelKind::Map);
        assert_eq!(three.iter().map(|(_, r)| r[2]).sum::<u32>(), 320);
        // A wide map's panel is wider.
        let wide = place(&Layout::auto(2), 1600, 400, 2.0);
        assert_eq!((wide[0].1[2], wide[1].1[2], wide[2].1[2]), (400, 800, 400));
        // A frame one pixel wide keeps one panel per row.
        let thin = place(&Layout::auto(2), 1, 10, 1.0);
        assert_eq!(thin.len(), 1);
        assert_eq!(area(&thin), 10);
    }
}
