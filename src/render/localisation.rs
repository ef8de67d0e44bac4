//! What a run localised by AMCL shows of its filter: the returns of the last scan its scanner
//! took (read again from the record: the scan's number and the true pose it was taken at) and
//! the particle cloud of the filter's last update, as small translucent squares drawn with
//! MPPI's samples in the chase and map views (`render.lidar`, `render.particles`).

use super::geometry::{self, MeshBuilder};
use crate::run::Record;
use crate::sensing::lidar::Scanner;

/// The scan's returns: a red as RViz draws a LaserScan, nearly opaque.
const RETURN_COLOUR: [u8; 3] = [228, 26, 28];
const RETURN_OPACITY: f32 = 0.9;
/// The particles, in the run's colour, half seen through.
const PARTICLE_OPACITY: f32 = 0.5;

/// A run's scanner to read its scans again, where it ran on AMCL and the scenario draws its
/// returns.
pub(super) fn scanner(record: &Record) -> Option<Scanner> {
    record.scanner().filter(|_| record.scenario.render.lidar)
}

/// Appends `record`'s returns and particles at `t_s` as squares of side `dot_m` on the plane
/// `z` (the particles a little below the returns), `colour` the run's.
pub(super) fn dots(
    b: &mut MeshBuilder,
    (record, scanner): (&Record, Option<&Scanner>),
    t_s: f64,
    dot_m: f32,
    z: f32,
    colour: [f32; 4],
) {
    let Some(filter) = &record.trace.filter else {
        return;
    };
    if record.scenario.render.particles
        && let Some(cloud) = filter.cloud_at(t_s)
    {
        let start = b.vertices.len();
        for &[x, y] in cloud {
            square(b, [x, y], 0.8 * dot_m, z, colour);
        }
        for v in &mut b.vertices[start..] {
            v.normal = [PARTICLE_OPACITY, 0.0, 1.0];
        }
    }
    if let (Some(scanner), Some((taken_s, number))) = (scanner, filter.scan_at(t_s)) {
        let from = record.trace.sample_at(taken_s).pose;
        let red = geometry::tagged(RETURN_COLOUR, geometry::UNLIT);
        let start = b.vertices.len();
        for [x, y] in scanner.returns(from, number) {
            square(b, [x as f32, y as f32], dot_m, z + 0.0005, red);
        }
        for v in &mut b.vertices[start..] {
            v.normal = [RETURN_OPACITY, 0.0, 1.0];
        }
    }
}

fn square(b: &mut MeshBuilder, [x, y]: [f32; 2], side: f32, z: f32, colour: [f32; 4]) {
    let h = side / 2.0;
    b.ground_rect([x - h, y - h], [x + h, y + h], z, colour);
}
