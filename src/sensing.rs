//! Where the controller's pose comes from: the simulator's truth, dead reckoning on the commands
//! or on the wheels' measured speeds, noisy absolute fixes, or a filter that fuses them.
//!
//! A [`Localizer`] is asked for the pose at each decision and told what happened after each
//! advance; the controller never learns which one fed it. A new pose source is one new type here
//! (or one new file beside it) plus one line in [`for_run`].

pub mod amcl;
pub mod lidar;

use glam::{DMat3, DVec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::control::{arc_step, forward};
use crate::plan::Plan;
use crate::planar::{Pose2, WheelSpeeds, pose_at_time, wrap};
use crate::scenario::{ControlParams, Mode, PredictSource, SensingParams, SensingSource};

/// A source of the pose the controller is given.
pub trait Localizer {
    /// Short name for reports ("truth", "odometry", "encoders", "fixes", "fused").
    fn name(&self) -> &'static str;

    /// The pose the controller is given at `t_s`; `truth` is the simulator's pose then.
    fn estimate(&mut self, t_s: f64, truth: Pose2) -> Pose2;

    /// Whether [`Localizer::estimate`] is the truth (then traces need not store it).
    fn is_truth(&self) -> bool {
        false
    }

    /// Told after each advance: the wheel speeds commanded, those the robot measured (where it
    /// measures them), and for how long.
    fn advanced(&mut self, _commanded: WheelSpeeds, _measured: Option<WheelSpeeds>, _dt_s: f64) {}

    /// A fix that arrived since the last call, for drawing.
    fn take_new_fix(&mut self) -> Option<Pose2> {
        None
    }

    /// How uncertain the last estimate's position is, as a σ per axis (m): the fixes' stated
    /// noise, or the filter's covariance. 0 where the source takes itself as exact (the truth,
    /// and dead reckoning, which is the article's lesson).
    fn position_sigma_m(&self) -> f64 {
        0.0
    }

    /// A particle filter's state after the last estimate (how many particles, whether its
    /// convergence flag is set); `None` for a source that is not one.
    fn filter_state(&self) -> Option<FilterState> {
        None
    }

    /// A particle filter's particles' positions (m), for drawing; none for other sources.
    fn particle_positions(&self) -> Vec<[f32; 2]> {
        Vec::new()
    }
}

/// What a particle filter reports of itself after an estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterState {
    /// Its particles.
    pub particles: usize,
    /// Its convergence flag (Nav2's `pf_update_converged`).
    pub converged: bool,
    /// The number of the scan its scanner took for this estimate, if it took one.
    pub scan: Option<u64>,
    /// Where this estimate updated the filter: its pose and the set's covariance (x–x, x–y,
    /// y–y, heading), as Nav2's `amcl_pose` gives them.
    pub update: Option<(Pose2, [f64; 4])>,
}

/// The simulator's true pose: what the article's closed loop measures.
#[derive(Debug, Clone, Copy, Default)]
pub struct Truth;

impl Localizer for Truth {
    fn name(&self) -> &'static str {
        "truth"
    }

    fn estimate(&mut self, _t_s: f64, truth: Pose2) -> Pose2 {
        truth
    }

    fn is_truth(&self) -> bool {
        true
    }
}

/// Dead reckoning: wheel speeds integrated exactly from the first pose it was given — the
/// commanded ones (`odometry`) or the measured ones (`encoders`).
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    tread_m: f64,
    belief: Option<Pose2>,
    measured: bool,
}

impl DeadReckoning {
    /// Integrates the commanded speeds.
    pub fn new(tread_m: f64) -> Self {
        DeadReckoning {
            tread_m,
            belief: None,
            measured: false,
        }
    }

    /// Integrates the measured speeds (the commanded ones where the robot measures none).
    pub fn encoders(tread_m: f64) -> Self {
        DeadReckoning {
            measured: true,
            ..Self::new(tread_m)
        }
    }
}

impl Localizer for DeadReckoning {
    fn name(&self) -> &'static str {
        if self.measured {
            "encoders"
        } else {
            "odometry"
        }
    }

    fn estimate(&mut self, _t_s: f64, truth: Pose2) -> Pose2 {
        *self.belief.get_or_insert(truth)
    }

    fn advanced(&mut self, commanded: WheelSpeeds, measured: Option<WheelSpeeds>, dt_s: f64) {
        let wheels = if self.measured {
            measured.unwrap_or(commanded)
        } else {
            commanded
        };
        if let Some(belief) = &mut self.belief {
            let (v, omega) = forward(wheels, self.tread_m);
            *belief = arc_step(*belief, v, omega, dt_s);
        }
    }
}

/// Absolute fixes at a fixed rate: the true pose `latency_s` ago plus Gaussian noise from a
/// seeded generator; between fixes the last one is held.
pub struct Fixes {
    period_s: f64,
    latency_s: f64,
    position_sigma_m: f64,
    position: Normal<f64>,
    yaw: Normal<f64>,
    rng: ChaCha8Rng,
    /// The true poses seen so far, for fixes taken in the past.
    history: Vec<(f64, Pose2)>,
    /// The index of the next fix (fix k is taken at k × period).
    next: u64,
    last: Option<Pose2>,
    fresh: Option<Pose2>,
}

impl Fixes {
    /// The fixes of `params`, from its seed.
    pub fn new(params: &SensingParams) -> Self {
        let normal =
            |sigma: f64| Normal::new(0.0, sigma).unwrap_or(Normal::new(0.0, 0.0).expect("σ = 0"));
        Fixes {
            period_s: 1.0 / params.fix_rate_hz,
            latency_s: params.latency_s,
            position_sigma_m: params.position_sigma_m,
            position: normal(params.position_sigma_m),
            yaw: normal(params.yaw_sigma_deg.to_radians()),
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            history: Vec::new(),
            next: 0,
            last: None,
            fresh: None,
        }
    }

    /// The oldest time a fix still to come after `t_s` may have been taken at: poses before it
    /// are never read again.
    fn oldest_read_s(&self, t_s: f64) -> f64 {
        t_s - self.latency_s - 2.0 * self.period_s
    }

    /// The newest fix that has arrived by `t_s`, if a new one has: when it was taken, and the
    /// pose it gives.
    fn update(&mut self, t_s: f64, truth: Pose2) -> Option<(f64, Pose2)> {
        self.history.push((t_s, truth));
        let mut newest = None;
        while (self.next as f64) * self.period_s + self.latency_s <= t_s + 1e-9 {
            let taken = self.next as f64 * self.period_s;
            let true_then = pose_at_time(&self.history, taken, |&item| item);
            let fix = Pose2::new(
                true_then.x + self.position.sample(&mut self.rng),
                true_then.y + self.position.sample(&mut self.rng),
                wrap(true_then.yaw + self.yaw.sample(&mut self.rng)),
            );
            newest = Some((taken, fix));
            self.next += 1;
        }
        let keep_from = self.oldest_read_s(t_s);
        forget_before(&mut self.history, keep_from);
        if let Some((_, fix)) = newest {
            self.fresh = Some(fix);
        }
        newest
    }
}

impl Localizer for Fixes {
    fn name(&self) -> &'static str {
        "fixes"
    }

    fn estimate(&mut self, t_s: f64, truth: Pose2) -> Pose2 {
        if let Some((_, fix)) = self.update(t_s, truth) {
            self.last = Some(fix);
        }
        // Before the first fix arrives, the start pose (known at the start) stands in.
        *self.last.get_or_insert(truth)
    }

    fn take_new_fix(&mut self) -> Option<Pose2> {
        self.fresh.take()
    }

    fn position_sigma_m(&self) -> f64 {
        self.position_sigma_m
    }
}

/// An extended Kalman filter on (x, y, yaw): predicts with odometry or encoders at every
/// advance, corrects with each fix. A fix that arrives late is first carried forward by the
/// motion the odometry saw since it was taken.
pub struct Fused {
    fixes: Fixes,
    /// The prediction alone, never corrected, at every estimate: the motion between two times.
    odometry: Vec<(f64, Pose2)>,
    /// The prediction alone, integrated from the first pose.
    dead_reckoning: DeadReckoning,
    tread_m: f64,
    predict: PredictSource,
    state: Option<Pose2>,
    covariance: DMat3,
    /// Process noise per second: position, position, heading (variances).
    process: DVec3,
    /// Fix noise: position, position, heading (variances).
    measurement: DVec3,
}

impl Fused {
    /// The filter of `params` for a robot of tread `tread_m`.
    pub fn new(params: &SensingParams, tread_m: f64) -> Self {
        let position = params.position_sigma_m.powi(2).max(1e-12);
        let yaw = params.yaw_sigma_deg.to_radians().powi(2).max(1e-12);
        Fused {
            fixes: Fixes::new(params),
            odometry: Vec::new(),
            dead_reckoning: match params.predict {
                PredictSource::Odometry => DeadReckoning::new(tread_m),
                PredictSource::Encoders => DeadReckoning::encoders(tread_m),
            },
            tread_m,
            predict: params.predict,
            state: None,
            covariance: DMat3::ZERO,
            process: DVec3::new(
                params.process_position_sigma_m.powi(2),
                params.process_position_sigma_m.powi(2),
                params.process_yaw_sigma_deg.to_radians().powi(2),
            ),
            measurement: DVec3::new(position, position, yaw),
        }
    }

    fn correct(&mut self, state: Pose2, fix: Pose2) -> Pose2 {
        let innovation = DVec3::new(fix.x - state.x, fix.y - state.y, wrap(fix.yaw - state.yaw));
        let s = self.covariance + DMat3::from_diagonal(self.measurement);
        if s.determinant().abs() < 1e-300 {
            return state;
        }
        let gain = self.covariance * s.inverse();
        let step = gain * innovation;
        self.covariance = (DMat3::IDENTITY - gain) * self.covariance;
        Pose2::new(state.x + step.x, state.y + step.y, wrap(state.yaw + step.z))
    }
}

impl Localizer for Fused {
    fn name(&self) -> &'static str {
        "fused"
    }

    fn estimate(&mut self, t_s: f64, truth: Pose2) -> Pose2 {
        let state = *self.state.get_or_insert(truth);
        let now = self.dead_reckoning.estimate(t_s, truth);
        self.odometry.push((t_s, now));
        let state = match self.fixes.update(t_s, truth) {
            Some((taken_s, fix)) => {
                let then = pose_at_time(&self.odometry, taken_s, |&item| item);
                self.correct(state, carried(fix, then, now))
            }
            None => state,
        };
        forget_before(&mut self.odometry, self.fixes.oldest_read_s(t_s));
        self.state = Some(state);
        state
    }

    fn advanced(&mut self, commanded: WheelSpeeds, measured: Option<WheelSpeeds>, dt_s: f64) {
        let Some(state) = self.state else {
            return;
        };
        let wheels = match self.predict {
            PredictSource::Odometry => commanded,
            PredictSource::Encoders => measured.unwrap_or(commanded),
        };
        let (v, omega) = forward(wheels, self.tread_m);
        let (sin, cos) = state.yaw.sin_cos();
        // The motion's Jacobian in the state, to first order.
        let f = DMat3::from_cols(
            DVec3::X,
            DVec3::Y,
            DVec3::new(-v * dt_s * sin, v * dt_s * cos, 1.0),
        );
        self.covariance =
            f * self.covariance * f.transpose() + DMat3::from_diagonal(self.process * dt_s);
        self.state = Some(arc_step(state, v, omega, dt_s));
        self.dead_reckoning.advanced(commanded, measured, dt_s);
    }

    fn take_new_fix(&mut self) -> Option<Pose2> {
        self.fixes.take_new_fix()
    }

    fn position_sigma_m(&self) -> f64 {
        self.covariance
            .x_axis
            .x
            .max(self.covariance.y_axis.y)
            .sqrt()
    }
}

/// Drops the timed poses before `keep_from_s`, all but the last of them (a time between it and
/// the next is still interpolated), in batches rather than at every call.
fn forget_before(timed: &mut Vec<(f64, Pose2)>, keep_from_s: f64) {
    let stale = timed.partition_point(|&(t, _)| t < keep_from_s);
    if stale > 64 {
        timed.drain(..stale - 1);
    }
}

/// `fix`, taken where the odometry said `then`, carried forward by the distance the odometry saw
/// from there to `now`, in the fix's own frame. Its heading is kept: a skid-steer robot turns
/// less than its commands say, and carrying the odometry's turn made the Husky's heading worse
/// (measured over 50 seeds of the poor localizer: 16 runs touching a wall against 1).
fn carried(fix: Pose2, then: Pose2, now: Pose2) -> Pose2 {
    if now.x == then.x && now.y == then.y {
        return fix;
    }
    let [ahead, left] = then.local(now.position());
    let (sin, cos) = fix.yaw.sin_cos();
    Pose2::new(
        fix.x + cos * ahead - sin * left,
        fix.y + sin * ahead + cos * left,
        fix.yaw,
    )
}

/// The pose source a run of `mode` uses: the truth for the open loop, dead reckoning for
/// `--mode odometry`, and for the closed loop the scenario's `[sensing]` choice.
pub fn for_run(
    mode: Mode,
    sensing: &SensingParams,
    control: &ControlParams,
    plan: &Plan,
) -> Box<dyn Localizer> {
    let tread = control.tread();
    match (mode, sensing.source) {
        // A logged run is never driven; were it, the truth is what it logged.
        (Mode::Open | Mode::Log, _) | (Mode::Closed, SensingSource::Truth) => Box::new(Truth),
        (Mode::Odometry, _) | (Mode::Closed, SensingSource::Odometry) => {
            Box::new(DeadReckoning::new(tread))
        }
        (Mode::Closed, SensingSource::Encoders) => Box::new(DeadReckoning::encoders(tread)),
        (Mode::Closed, SensingSource::Fixes) => Box::new(Fixes::new(sensing)),
        (Mode::Closed, SensingSource::Fused) => Box::new(Fused::new(sensing, tread)),
        (Mode::Closed, SensingSource::Amcl) => {
            let scanner = lidar::Scanner::new(sensing, &plan.grid, plan.cell_size_m);
            // The odometry as the robot's base controller reports it: over the tread its
            // twists are turned into wheel speeds with (a skid-steered robot's is wider).
            let odometry_tread = control.twist_tread();
            let params = amcl::FilterParams::from_keys(&sensing.amcl, scanner.spec.range_max);
            let initial = sensing
                .amcl
                .initial_pose
                .map(|[x, y, yaw]| Pose2::new(x, y, yaw));
            Box::new(amcl::AmclLocalizer::new(
                plan,
                (params, initial),
                scanner,
                odometry_tread,
                sensing.seed,
            ))
        }
    }
}

/// The pose source of `mode` alone, as the article has it: truth, or dead reckoning.
pub fn for_mode(mode: Mode, tread_m: f64) -> Box<dyn Localizer> {
    match mode {
        Mode::Open | Mode::Closed | Mode::Log => Box::new(Truth),
        Mode::Odometry => Box::new(DeadReckoning::new(tread_m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn a_late_fix_is_carried_forward_by_the_odometry_in_its_own_frame() {
        // The odometry moved 1 m ahead (along +x, facing +x) since the fix was taken; the fix
        // says the robot faces +y: it is carried 1 m along +y, its heading kept.
        let then = Pose2::new(0.0, 0.0, 0.0);
        let now = Pose2::new(1.0, 0.0, 0.3);
        let fix = Pose2::new(5.0, 5.0, std::f64::consts::FRAC_PI_2);
        let moved = carried(fix, then, now);
        assert!((moved.x - 5.0).abs() < 1e-12 && (moved.y - 6.0).abs() < 1e-12);
        assert_eq!(moved.yaw, fix.yaw);
        // No motion since: the fix as it is.
        assert_eq!(carried(fix, now, now), fix);
    }

    #[test]
    fn dead_reckoning_starts_from_the_first_pose_and_ignores_the_truth_after() {
        let mut odometry = DeadReckoning::new(0.5);
        let start = Pose2::new(1.0, 2.0, 0.0);
        assert_eq!(odometry.estimate(0.0, start), start);
        let forward = WheelSpeeds {
            left: 1.0,
            right: 1.0,
        };
        odometry.advanced(forward, Some(WheelSpeeds::STOP), 2.0);
        let believed = odometry.estimate(2.0, Pose2::new(-5.0, -5.0, 1.0));
        assert_eq!(believed, Pose2::new(3.0, 2.0, 0.0));
        assert!(!odometry.is_truth());
        // Encoders integrate what was measured instead.
        let mut encoders = DeadReckoning::encoders(0.5);
        encoders.estimate(0.0, start);
        encoders.advanced(
            forward,
            Some(WheelSpeeds {
                left: 0.5,
                right: 0.5,
            }),
            2.0,
        );
        assert_eq!(encoders.estimate(2.0, start), Pose2::new(2.0, 2.0, 0.0));
    }

    #[test]
    fn truth_is_the_truth() {
        let pose = Pose2::new(1.0, 2.0, 3.0);
        assert_eq!(Truth.estimate(0.0, pose), pose);
        assert!(Truth.is_truth());
    }

    fn sensing() -> SensingParams {
        Scenario::article().unwrap().sensing
    }

    #[test]
    fn fixes_arrive_at_their_rate_with_seeded_noise_and_hold_between() {
        let params = SensingParams {
            fix_rate_hz: 10.0,
            ..sensing()
        };
        let truth = Pose2::new(5.0, 5.0, 0.0);
        let run = |seed: u64| {
            let mut fixes = Fixes::new(&SensingParams {
                seed,
                ..params.clone()
            });
            (0..20)
                .map(|k| fixes.estimate(k as f64 * 0.05, truth))
                .collect::<Vec<_>>()
        };
        let a = run(1);
        assert_eq!(a, run(1), "the same seed, the same fixes");
        assert_ne!(a, run(2), "another seed, other fixes");
        // A fix every 0.1 s: held over the tick between.
        assert_eq!(a[1], a[0]);
        assert_ne!(a[2], a[1]);
        assert!(a.iter().all(|p| p.distance_to([5.0, 5.0]) < 0.5));
    }

    #[test]
    fn latency_delays_the_fixes() {
        let params = SensingParams {
            latency_s: 0.3,
            position_sigma_m: 0.0,
            yaw_sigma_deg: 0.0,
            ..sensing()
        };
        let mut fixes = Fixes::new(&params);
        // Moving along x at 1 m/s: the fix at 0.5 s shows where the robot was at 0.2 s.
        let mut seen = Pose2::default();
        for k in 0..=10 {
            let t = k as f64 * 0.05;
            seen = fixes.estimate(t, Pose2::new(t, 0.0, 0.0));
        }
        assert!((seen.x - 0.2).abs() < 1e-9, "{seen:?}");
    }

    #[test]
    fn the_filter_beats_the_fixes_alone_when_the_odometry_is_right() {
        let params = SensingParams {
            position_sigma_m: 0.2,
            ..sensing()
        };
        let mut fixes = Fixes::new(&params);
        let mut fused = Fused::new(&params, 0.5);
        let wheels = WheelSpeeds {
            left: 0.5,
            right: 0.5,
        };
        let (mut fix_error, mut fused_error) = (0.0, 0.0);
        for k in 0..400 {
            let t = k as f64 * 0.05;
            let truth = Pose2::new(0.5 * t, 0.0, 0.0);
            fix_error += fixes
                .estimate(t, truth)
                .distance_to(truth.position())
                .powi(2);
            fused_error += fused
                .estimate(t, truth)
                .distance_to(truth.position())
                .powi(2);
            fused.advanced(wheels, None, 0.05);
        }
        assert!(
            fused_error < fix_error / 2.0,
            "fused {fused_error} vs fixes {fix_error}"
        );
    }
}
