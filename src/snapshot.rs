//! Image comparison for snapshot tests: NVIDIA's FLIP perceptual metric (nv-flip), judged the way
//! wgpu's own image tests judge it — a bound on the mean error and one on a high percentile, so a
//! few anti-aliased edge pixels may differ but a moved wall may not.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output::{encode_png, write_atomic};

/// How different two images may be. FLIP errors run from 0 (identical) to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Largest mean FLIP error. Default 0.005.
    pub mean: f32,
    /// Which percentile of the per-pixel errors is bounded. Default 0.99.
    pub percentile: f32,
    /// Largest error at that percentile. Default 0.15.
    pub percentile_max: f32,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            mean: 0.005,
            percentile: 0.99,
            percentile_max: 0.15,
        }
    }
}

impl Tolerance {
    /// Checks the thresholds are numbers in range.
    pub fn validate(&self) -> Result<()> {
        let unit = |name: &str, v: f32| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::Usage(format!("{name} {v}: must be between 0 and 1")))
            }
        };
        unit("--mean", self.mean)?;
        unit("--percentile", self.percentile)?;
        unit("--percentile-max", self.percentile_max)
    }
}

/// What a comparison measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// Mean FLIP error over the image.
    pub mean: f32,
    /// The error at the tolerance's percentile.
    pub at_percentile: f32,
    /// Largest FLIP error of a pixel.
    pub max: f32,
    /// Pixels whose colour differs at all.
    pub differing_pixels: usize,
    /// Whether the images match within the tolerance.
    pub pass: bool,
    /// The FLIP error map in the magma colour map, RGB8.
    pub diff_rgb: Vec<u8>,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FLIP mean {:.5}, percentile {:.5}, max {:.5}, {} pixels differ",
            self.mean, self.at_percentile, self.max, self.differing_pixels
        )
    }
}

/// An RGBA8 image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// RGBA8 pixels, row-major, top row first.
    pub rgba: Vec<u8>,
}

impl From<crate::render::Frame> for Image {
    fn from(frame: crate::render::Frame) -> Self {
        Image {
            width: frame.width,
            height: frame.height,
            rgba: frame.rgba,
        }
    }
}

impl Image {
    /// Reads a PNG (or any format the image crate reads); the error names the file.
    pub fn read(path: &Path) -> Result<Self> {
        let image = image::open(path)
            .map_err(|e| Error::Image(format!("{}: not a readable image: {e}", path.display())))?
            .to_rgba8();
        Ok(Image {
            width: image.width(),
            height: image.height(),
            rgba: image.into_raw(),
        })
    }

    /// The image as a PNG file's bytes.
    pub fn png(&self) -> Result<Vec<u8>> {
        encode_png(
            self.width,
            self.height,
            &self.rgba,
            image::ExtendedColorType::Rgba8,
        )
    }

    fn rgb(&self) -> Vec<u8> {
        self.rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect()
    }
}

/// Compares `actual` against `expected` with FLIP. Different sizes are an error, not a panic.
pub fn compare(expected: &Image, actual: &Image, tolerance: &Tolerance) -> Result<Difference> {
    tolerance.validate()?;
    if (expected.width, expected.height) != (actual.width, actual.height) {
        return Err(Error::Image(format!(
            "the images differ in size: expected {}×{}, actual {}×{}",
            expected.width, expected.height, actual.width, actual.height
        )));
    }
    if expected.width == 0 || expected.height == 0 {
        return Err(Error::Image("the images are empty".into()));
    }
    let differing_pixels = expected
        .rgba
        .chunks_exact(4)
        .zip(actual.rgba.chunks_exact(4))
        .filter(|(a, b)| a[..3] != b[..3])
        .count();
    let reference =
        nv_flip::FlipImageRgb8::with_data(expected.width, expected.height, &expected.rgb());
    let test = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &actual.rgb());
    let error_map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&error_map);
    let mean = pool.mean();
    let at_percentile = pool.get_percentile(tolerance.percentile, true);
    let max = pool.max_value();
    let diff_rgb = error_map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    Ok(Difference {
        mean,
        at_percentile,
        max,
        differing_pixels,
        pass: mean <= tolerance.mean && at_percentile <= tolerance.percentile_max,
        diff_rgb,
    })
}

/// Where the images of a failed comparison go: beside the expected image.
pub fn failure_paths(expected: &Path) -> (PathBuf, PathBuf) {
    let stem = expected
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    (
        expected.with_file_name(format!("{stem}-actual.png")),
        expected.with_file_name(format!("{stem}-diff.png")),
    )
}

/// Writes the actual image and the difference map beside `expected`; returns their paths.
pub fn write_failure(
    expected: &Path,
    actual: &Image,
    difference: &Difference,
) -> Result<(PathBuf, PathBuf)> {
    let (actual_path, diff_path) = failure_paths(expected);
    write_atomic(&actual_path, &actual.png()?)?;
    let diff_png = encode_png(
        actual.width,
        actual.height,
        &difference.diff_rgb,
        image::ExtendedColorType::Rgb8,
    )?;
    write_atomic(&diff_path, &diff_png)?;
    Ok((actual_path, diff_path))
}

/// What a snapshot check did.
#[derive(Debug, Clone, PartialEq)]
pub enum SnapshotOutcome {
    /// The golden matched within tolerance.
    Matched(Difference),
    /// There was no golden (or `PATHREEL_BLESS=1`): it was written.
    Written(PathBuf),
    /// There was no golden and `CI` is set: nothing was written, and the check fails.
    Missing(PathBuf),
    /// Outside tolerance: the actual and difference images were written beside the golden.
    Mismatch {
        /// How far apart the images are.
        difference: Difference,
        /// Where the actual image was written.
        actual: PathBuf,
        /// Where the difference image was written.
        diff: PathBuf,
    },
}

/// What to do about goldens: rewrite them all (`PATHREEL_BLESS=1`), and whether a missing one
/// is written (on a developer's machine) or a failure (under CI, where writing it would make a
/// test pass that compared nothing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GoldenPolicy {
    /// Rewrite every golden.
    pub bless: bool,
    /// A missing golden fails the check instead of being written.
    pub missing_fails: bool,
}

impl GoldenPolicy {
    /// `PATHREEL_BLESS=1` blesses; `CI` set to anything but empty, `0` or `false` makes a
    /// missing golden fail.
    pub fn from_env() -> Self {
        let ci = std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"));
        GoldenPolicy {
            bless: std::env::var("PATHREEL_BLESS").is_ok_and(|v| v == "1"),
            missing_fails: ci,
        }
    }
}

/// The message for a golden missing under CI: which file, and how to make it.
pub fn missing_golden_message(golden: &Path) -> String {
    format!(
        "golden {} is missing and CI is set, so nothing was compared: run the tests once \
         without CI (or with PATHREEL_BLESS=1) to write it, look at it, and commit it",
        golden.display()
    )
}

/// Checks `actual` against the golden at `golden` under the environment's [`GoldenPolicy`]: a
/// missing golden is written (or, under CI, reported missing), `PATHREEL_BLESS=1` rewrites it, a
/// mismatch leaves `-actual` and `-diff` images beside it, a match removes stale ones.
pub fn check(golden: &Path, actual: &Image, tolerance: &Tolerance) -> Result<SnapshotOutcome> {
    check_with(golden, actual, tolerance, GoldenPolicy::from_env())
}

/// [`check`] with an explicit policy.
pub fn check_with(
    golden: &Path,
    actual: &Image,
    tolerance: &Tolerance,
    policy: GoldenPolicy,
) -> Result<SnapshotOutcome> {
    if !policy.bless && !golden.exists() && policy.missing_fails {
        return Ok(SnapshotOutcome::Missing(golden.to_path_buf()));
    }
    if policy.bless || !golden.exists() {
        if let Some(dir) = golden.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        write_atomic(golden, &actual.png()?)?;
        return Ok(SnapshotOutcome::Written(golden.to_path_buf()));
    }
    let expected = Image::read(golden)?;
    let difference = compare(&expected, actual, tolerance)?;
    if difference.pass {
        let (actual_path, diff_path) = failure_paths(golden);
        let _ = std::fs::remove_file(actual_path);
        let _ = std::fs::remove_file(diff_path);
        return Ok(SnapshotOutcome::Matched(difference));
    }
    let (actual_path, diff_path) = write_failure(golden, actual, &difference)?;
    Ok(SnapshotOutcome::Mismatch {
        difference,
        actual: actual_path,
        diff: diff_path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> Image {
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let [r, g, b] = f(x, y);
                rgba.extend_from_slice(&[r, g, b, 255]);
            }
        }
        Image {
            width: w,
            height: h,
            rgba,
        }
    }

    #[test]
    fn identical_images_pass_with_zero_error() {
        let a = image(32, 32, |x, y| [(x * 8) as u8, (y * 8) as u8, 100]);
        let d = compare(&a, &a, &Tolerance::default()).unwrap();
        assert!(d.pass && d.mean == 0.0 && d.differing_pixels == 0, "{d}");
    }

    #[test]
    fn scattered_small_drift_passes_a_moved_block_fails() {
        let a = image(64, 64, |x, _| {
            if x < 32 {
                [200, 200, 200]
            } else {
                [60, 60, 60]
            }
        });
        // One pixel in two hundred off by a few levels: the drift seen between backends.
        let nudged = image(64, 64, |x, y| {
            let base = if x < 32 { 200u8 } else { 60 };
            if (x * 7 + y * 13) % 200 == 0 {
                [base + 8, base - 4, base]
            } else {
                [base; 3]
            }
        });
        let d = compare(&a, &nudged, &Tolerance::default()).unwrap();
        assert!(d.pass, "{d}");
        let moved = image(64, 64, |x, y| {
            if (20..40).contains(&x) && (20..40).contains(&y) {
                [220, 30, 30]
            } else if x < 32 {
                [200, 200, 200]
            } else {
                [60, 60, 60]
            }
        });
        let d = compare(&a, &moved, &Tolerance::default()).unwrap();
        assert!(!d.pass, "{d}");
    }

    #[test]
    fn a_missing_golden_fails_under_ci_and_is_written_elsewhere() {
        let dir = tempfile::tempdir().unwrap();
        let golden = dir.path().join("g.png");
        let a = image(4, 4, |_, _| [9; 3]);
        let ci = GoldenPolicy {
            bless: false,
            missing_fails: true,
        };
        let outcome = check_with(&golden, &a, &Tolerance::default(), ci).unwrap();
        assert_eq!(outcome, SnapshotOutcome::Missing(golden.clone()));
        assert!(!golden.exists(), "nothing is written under CI");
        assert!(missing_golden_message(&golden).contains("g.png"));
        let here = GoldenPolicy::default();
        let outcome = check_with(&golden, &a, &Tolerance::default(), here).unwrap();
        assert_eq!(outcome, SnapshotOutcome::Written(golden.clone()));
        let outcome = check_with(&golden, &a, &Tolerance::default(), ci).unwrap();
        assert!(
            matches!(outcome, SnapshotOutcome::Matched(_)),
            "{outcome:?}"
        );
    }

    #[test]
    fn different_sizes_are_an_error() {
        let e = compare(
            &image(4, 4, |_, _| [0; 3]),
            &image(5, 4, |_, _| [0; 3]),
            &Tolerance::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("4×4") && e.contains("5×4"), "{e}");
    }

    #[test]
    fn out_of_range_tolerances_are_rejected() {
        let t = Tolerance {
            mean: 2.0,
            ..Default::default()
        };
        let a = image(4, 4, |_, _| [0; 3]);
        assert!(
            compare(&a, &a, &t)
                .unwrap_err()
                .to_string()
                .contains("--mean")
        );
    }
}
