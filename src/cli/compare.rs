//! `pathreel compare`: two images against each other with the FLIP metric.

use std::process::ExitCode;

use anyhow::Result;

use super::*;

pub(super) fn exec(
    expected: &std::path::Path,
    actual: &std::path::Path,
    tolerance: &pathreel::snapshot::Tolerance,
) -> Result<ExitCode> {
    use pathreel::snapshot::{Image, compare, write_failure};
    tolerance.validate()?;
    let (expected_image, actual_image) = (Image::read(expected)?, Image::read(actual)?);
    let difference = compare(&expected_image, &actual_image, tolerance)?;
    if difference.pass {
        // A match clears the images an earlier mismatch left.
        let (stale_actual, stale_diff) = pathreel::snapshot::failure_paths(expected);
        let _ = std::fs::remove_file(stale_actual);
        let _ = std::fs::remove_file(stale_diff);
        outln!("match: {difference}");
        return Ok(ExitCode::SUCCESS);
    }
    let (actual_path, diff_path) = write_failure(expected, &actual_image, &difference)?;
    outln!(
        "MISMATCH: {difference} (tolerance: mean ≤ {}, {}th percentile ≤ {}); wrote {} and {}",
        tolerance.mean,
        tolerance.percentile * 100.0,
        tolerance.percentile_max,
        actual_path.display(),
        diff_path.display()
    );
    Ok(ExitCode::from(1))
}
