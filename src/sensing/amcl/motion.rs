//! Nav2's differential motion model (nav2_amcl's `DifferentialMotionModel`): the odometry's
//! motion since the last update split into a first rotation, a translation and a second
//! rotation, each particle moved by its own noisy copy of the three. Rotations are folded for
//! driving backwards (a turn of nearly π counts as a small one), as Nav2 does.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::planar::{Pose2, wrap};

/// Nav2's `alpha1`–`alpha4`: rotation noise from rotation and from translation, translation
/// noise from translation and from rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionNoise {
    /// Rotation from rotation.
    pub alpha1: f64,
    /// Rotation from translation.
    pub alpha2: f64,
    /// Translation from translation.
    pub alpha3: f64,
    /// Translation from rotation.
    pub alpha4: f64,
}

/// The odometry's motion from `old` to `new`, as the three steps and their folded noise terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The first rotation (rad).
    pub rot1: f64,
    /// The translation (m).
    pub trans: f64,
    /// The second rotation (rad).
    pub rot2: f64,
    rot1_noise: f64,
    rot2_noise: f64,
}

impl Motion {
    /// The motion the odometry saw between two of its poses.
    pub fn between(old: Pose2, new: Pose2) -> Self {
        let (dx, dy) = (new.x - old.x, new.y - old.y);
        let trans = dx.hypot(dy);
        // Too short a move has no direction of its own.
        let rot1 = if trans < 0.01 {
            0.0
        } else {
            wrap(dy.atan2(dx) - old.yaw)
        };
        let rot2 = wrap(wrap(new.yaw - old.yaw) - rot1);
        let folded = |r: f64| wrap(r).abs().min(wrap(r - std::f64::consts::PI).abs());
        Motion {
            rot1,
            trans,
            rot2,
            rot1_noise: folded(rot1),
            rot2_noise: folded(rot2),
        }
    }

    /// The standard deviations of the first rotation, the translation and the second rotation.
    pub fn sigmas(&self, a: &MotionNoise) -> [f64; 3] {
        let t2 = self.trans * self.trans;
        [
            (a.alpha1 * self.rot1_noise.powi(2) + a.alpha2 * t2).sqrt(),
            (a.alpha3 * t2 + a.alpha4 * (self.rot1_noise.powi(2) + self.rot2_noise.powi(2))).sqrt(),
            (a.alpha1 * self.rot2_noise.powi(2) + a.alpha2 * t2).sqrt(),
        ]
    }

    /// `pose` moved by a noisy copy of this motion, its steps' standard deviations `sigmas`
    /// ([`Motion::sigmas`]).
    pub fn sample(&self, pose: Pose2, sigmas: [f64; 3], rng: &mut impl Rng) -> Pose2 {
        let [s1, st, s2] = sigmas;
        let mut gaussian = |sigma: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            sigma * z
        };
        let rot1 = wrap(self.rot1 - gaussian(s1));
        let trans = self.trans - gaussian(st);
        let rot2 = wrap(self.rot2 - gaussian(s2));
        let heading = pose.yaw + rot1;
        Pose2::new(
            pose.x + trans * heading.cos(),
            pose.y + trans * heading.sin(),
            wrap(pose.yaw + rot1 + rot2),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    const NOISE: MotionNoise = MotionNoise {
        alpha1: 0.2,
        alpha2: 0.2,
        alpha3: 0.2,
        alpha4: 0.2,
    };

    #[test]
    fn the_motion_splits_into_rotation_translation_rotation() {
        let m = Motion::between(Pose2::new(1.0, 1.0, 0.0), Pose2::new(2.0, 2.0, 1.0));
        assert!((m.rot1 - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((m.trans - 2f64.sqrt()).abs() < 1e-12);
        assert!((m.rot2 - (1.0 - std::f64::consts::FRAC_PI_4)).abs() < 1e-12);
        // Backwards: the first rotation is π, folded to 0 for the noise.
        let back = Motion::between(Pose2::new(0.0, 0.0, 0.0), Pose2::new(-1.0, 0.0, 0.0));
        assert!((back.rot1.abs() - std::f64::consts::PI).abs() < 1e-12);
        let [s1, st, s2] = back.sigmas(&NOISE);
        assert!((s1 - 0.2f64.sqrt()).abs() < 1e-9 && (st - 0.2f64.sqrt()).abs() < 1e-9);
        assert!((s2 - 0.2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn samples_have_the_alphas_mean_and_variance() {
        // A straight metre: the translation's σ² = alpha3 · 1², the heading's the sum of two
        // rotations' σ² = 2 · alpha2 · 1².
        let m = Motion::between(Pose2::default(), Pose2::new(1.0, 0.0, 0.0));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 40_000;
        let samples: Vec<Pose2> = (0..n)
            .map(|_| m.sample(Pose2::default(), m.sigmas(&NOISE), &mut rng))
            .collect();
        let mean = |f: &dyn Fn(&Pose2) -> f64| samples.iter().map(f).sum::<f64>() / n as f64;
        let var = |f: &dyn Fn(&Pose2) -> f64| {
            let m = mean(f);
            samples.iter().map(|p| (f(p) - m).powi(2)).sum::<f64>() / (n - 1) as f64
        };
        let distance = |p: &Pose2| p.x.hypot(p.y);
        assert!((mean(&distance) - 1.0).abs() < 0.02, "{}", mean(&distance));
        assert!((var(&distance) - 0.2).abs() < 0.02, "{}", var(&distance));
        assert!(mean(&|p| p.yaw).abs() < 0.02);
        assert!((var(&|p| p.yaw) - 0.4).abs() < 0.03, "{}", var(&|p| p.yaw));
    }
}
