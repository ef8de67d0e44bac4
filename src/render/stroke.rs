//! Strokes: a polyline drawn as a band of constant width, the way a pen draws it — rectangles
//! along its pieces, round caps at its ends, and at each corner a join that fills the outer
//! wedge (a miter where the turn is gentle enough, else a round fan). The band is exactly the
//! points within half a width of the line, give or take `tolerance` outward: every round part is
//! a polygon drawn around its circle, never inside it, so nothing within half a width is left
//! out and nothing farther than half a width plus `tolerance` is covered.

use rapier3d::glamx::glam::Vec2;

/// Points nearer together than this (m) are one point.
const SAME_POINT: f32 = 1e-6;

/// A stroke's width and how far its round parts may reach past it.
#[derive(Debug, Clone, Copy)]
pub struct Pen {
    half_width: f32,
    /// The largest angle one edge of a round part may span.
    max_step: f32,
}

impl Pen {
    /// A pen `width` wide whose round parts stand out at most `tolerance` past half the width.
    pub fn new(width: f32, tolerance: f32) -> Self {
        let half_width = width / 2.0;
        // An edge tangent to the circle, spanning `step`, reaches out to r / cos(step / 2).
        let ratio = half_width / (half_width + tolerance.max(1e-6));
        let max_step =
            (2.0 * ratio.clamp(-1.0, 1.0).acos()).clamp(0.05, std::f32::consts::FRAC_PI_2);
        Pen {
            half_width,
            max_step,
        }
    }

    /// How wide it draws.
    pub fn width(&self) -> f32 {
        2.0 * self.half_width
    }

    /// The whole stroke of `points`: round caps, joins at every corner. A polyline of one point
    /// (or of one point repeated) is a dot.
    pub fn polyline(&self, points: &[Vec2], out: &mut Vec<[Vec2; 3]>) {
        let points = distinct(points);
        match points.as_slice() {
            [] => {}
            [only] => self.dot(*only, out),
            _ => {
                for (i, pair) in points.windows(2).enumerate() {
                    let previous = (i > 0).then(|| points[i - 1]);
                    let next = points.get(i + 2).copied();
                    self.piece(previous, pair[0], pair[1], next, out);
                }
            }
        }
    }

    /// One piece from `a` to `b` of a longer stroke: its rectangle, the join with the piece
    /// before (from `previous`), or a cap where there is none, and a cap at `b` where no piece
    /// follows (`next` is `None`). A zero-length piece adds nothing.
    pub fn piece(
        &self,
        previous: Option<Vec2>,
        a: Vec2,
        b: Vec2,
        next: Option<Vec2>,
        out: &mut Vec<[Vec2; 3]>,
    ) {
        if (b - a).length() < SAME_POINT {
            return;
        }
        let direction = (b - a).normalize();
        match previous.and_then(|p| (a - p).try_normalize()) {
            Some(before) => self.join(a, before, direction, out),
            None => self.cap(a, -direction, out),
        }
        let n = direction.perp() * self.half_width;
        push(out, [a - n, b - n, b + n]);
        push(out, [a - n, b + n, a + n]);
        if next.is_none_or(|c| (c - b).length() < SAME_POINT) {
            self.cap(b, direction, out);
        }
    }

    /// A filled circle of the stroke's width around `at`.
    pub fn dot(&self, at: Vec2, out: &mut Vec<[Vec2; 3]>) {
        self.fan(at, Vec2::X, std::f32::consts::TAU, out);
    }

    /// The half circle at a stroke's end, bulging towards `outward`.
    fn cap(&self, at: Vec2, outward: Vec2, out: &mut Vec<[Vec2; 3]>) {
        self.fan(at, outward.perp(), -std::f32::consts::PI, out);
    }

    /// The outer wedge at a corner from a piece along `before` to one along `after`.
    fn join(&self, at: Vec2, before: Vec2, after: Vec2, out: &mut Vec<[Vec2; 3]>) {
        let turn = before.perp_dot(after).atan2(before.dot(after));
        if turn.abs() < 1e-6 {
            return;
        }
        // Turning left, the outer side is the right: sweep from the right normal of the piece
        // before, through the way it was heading, by the turn; turning right, the mirror.
        let start = if turn > 0.0 {
            -before.perp()
        } else {
            before.perp()
        };
        self.fan(at, start, turn, out);
    }

    /// A fan around `at` from the direction `from` through the signed angle `sweep`: its outer
    /// edges are tangent to the circle of half the width at both ends and at each step between,
    /// so the fan covers that sector of the circle and reaches at most `tolerance` beyond it.
    fn fan(&self, at: Vec2, from: Vec2, sweep: f32, out: &mut Vec<[Vec2; 3]>) {
        let r = self.half_width;
        let steps = (sweep.abs() / self.max_step).ceil().max(1.0);
        let step = sweep / steps;
        let corner = r / (step / 2.0).cos();
        let start = from.to_angle();
        let mut last = at + from * r;
        for k in 0..steps as usize {
            let middle = start + step * (k as f32 + 0.5);
            let point = at + Vec2::from_angle(middle) * corner;
            push(out, [at, last, point]);
            last = point;
        }
        push(out, [at, last, at + Vec2::from_angle(start + sweep) * r]);
    }
}

/// The points without repeats (points closer than [`SAME_POINT`] to the one before).
fn distinct(points: &[Vec2]) -> Vec<Vec2> {
    let mut kept: Vec<Vec2> = Vec::with_capacity(points.len());
    for &p in points {
        if kept.last().is_none_or(|&q| (p - q).length() >= SAME_POINT) {
            kept.push(p);
        }
    }
    kept
}

/// A triangle wound counter-clockwise seen from above; one with no area is left out.
fn push(out: &mut Vec<[Vec2; 3]>, [a, b, c]: [Vec2; 3]) {
    let area = (b - a).perp_dot(c - a);
    if area > 0.0 {
        out.push([a, b, c]);
    } else if area < 0.0 {
        out.push([a, c, b]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance from `p` to the polyline (f64, from the f32 points).
    fn distance(points: &[Vec2], p: Vec2) -> f64 {
        let p = p.as_dvec2();
        if points.len() == 1 {
            return p.distance(points[0].as_dvec2());
        }
        points
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0].as_dvec2(), w[1].as_dvec2());
                let ab = b - a;
                let t = if ab.length_squared() > 0.0 {
                    ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                p.distance(a + ab * t)
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn inside(triangles: &[[Vec2; 3]], p: Vec2) -> bool {
        let p = p.as_dvec2();
        triangles.iter().any(|t| {
            let [a, b, c] = t.map(|v| v.as_dvec2());
            let e = 1e-9;
            (b - a).perp_dot(p - a) >= -e
                && (c - b).perp_dot(p - b) >= -e
                && (a - c).perp_dot(p - c) >= -e
        })
    }

    /// A small deterministic generator (xorshift), so the test needs nothing and repeats.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, low: f32, high: f32) -> f32 {
            low + (high - low) * self.next()
        }
    }

    /// A polyline of the kinds traces are made of: a drive with jitter, sharp turns and
    /// reversals, stretches standing still, repeated points; or a lone point.
    fn polyline(rng: &mut Rng) -> Vec<Vec2> {
        let n = 1 + (rng.next() * 40.0) as usize;
        let mut p = Vec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let mut heading = rng.range(0.0, std::f32::consts::TAU);
        let mut points = vec![p];
        for _ in 1..n {
            match (rng.next() * 10.0) as u32 {
                0 => {}
                1 => heading += std::f32::consts::PI,
                2 => heading += rng.range(-2.5, 2.5),
                _ => heading += rng.range(-0.3, 0.3),
            }
            let step = match (rng.next() * 6.0) as u32 {
                0 => 0.0,
                1 => rng.range(0.0, 0.02),
                _ => rng.range(0.02, 0.6),
            };
            p += Vec2::from_angle(heading) * step;
            points.push(p);
        }
        points
    }

    #[test]
    fn a_stroke_covers_what_is_within_half_its_width_and_nothing_much_farther() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut triangles = Vec::new();
        let (mut probes_in, mut probes_out) = (0, 0);
        for case in 0..3000 {
            let points = polyline(&mut rng);
            let width = rng.range(0.02, 0.4);
            let tolerance = rng.range(0.001, 0.02);
            let pen = Pen::new(width, tolerance);
            triangles.clear();
            pen.polyline(&points, &mut triangles);
            let h = f64::from(width / 2.0);
            let (low, high) = points.iter().fold(
                (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            );
            let reach = width / 2.0 + 2.0 * tolerance;
            for _ in 0..150 {
                // Half the probes anywhere near, half close to the band's edge.
                let probe = if rng.next() < 0.5 {
                    Vec2::new(
                        rng.range(low.x - reach, high.x + reach),
                        rng.range(low.y - reach, high.y + reach),
                    )
                } else {
                    let near = points[(rng.next() * points.len() as f32) as usize % points.len()];
                    let r = width / 2.0 + rng.range(-1.5, 1.5) * tolerance;
                    near + Vec2::from_angle(rng.range(0.0, std::f32::consts::TAU)) * r
                };
                let d = distance(&points, probe);
                let covered = inside(&triangles, probe);
                // A margin for f32 corners on f64 distances.
                let slack = 1e-5 + 1e-6 * h;
                if d <= h - slack {
                    probes_in += 1;
                    assert!(
                        covered,
                        "case {case}: {probe} at {d} from the line (half width {h}) is not \
                         covered\npoints {points:?}"
                    );
                }
                if d >= h + f64::from(tolerance) + slack {
                    probes_out += 1;
                    assert!(
                        !covered,
                        "case {case}: {probe} at {d} from the line (half width {h}, tolerance \
                         {tolerance}) is covered\npoints {points:?}"
                    );
                }
            }
        }
        // The probes did land on both sides.
        assert!(
            probes_in > 100_000 && probes_out > 100_000,
            "{probes_in} in, {probes_out} out"
        );
    }

    #[test]
    fn joins_are_miters_where_the_turn_is_gentle_and_fans_where_it_is_sharp() {
        let pen = Pen::new(0.2, 0.005);
        let count = |turn: f32| {
            let mut t = Vec::new();
            let corner = Vec2::new(1.0, 0.0);
            pen.join(corner, Vec2::X, Vec2::from_angle(turn), &mut t);
            t.len()
        };
        assert_eq!(count(0.0), 0);
        assert_eq!(
            count(0.2),
            2,
            "a miter: two triangles up to the miter's point"
        );
        assert!(count(2.0) > 4, "a sharp turn is rounded");
        assert_eq!(count(-0.2), 2);
    }

    #[test]
    fn a_point_standing_still_is_a_dot() {
        let pen = Pen::new(0.2, 0.005);
        let mut t = Vec::new();
        let p = Vec2::new(3.0, 4.0);
        pen.polyline(&[p, p, p], &mut t);
        assert!(!t.is_empty());
        assert!(inside(&t, p + Vec2::new(0.099, 0.0)));
        assert!(!inside(&t, p + Vec2::new(0.106, 0.0)));
    }
}
